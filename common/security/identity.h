#pragma once
// alongside::security: the checks a fleet process makes of its DDS Security files before it
// hands them to Fast DDS (issue 9, docs/security.md), so that a bad file stops the process at
// start with a message naming the file and the problem instead of a participant that silently
// never matches. The layout is deploy/security/make-pki.sh's:
//
//   <dir>/identity_ca.pem, permissions_ca.pem, governance.p7s, crl.pem (optional)
//   <dir>/identities/<identity>/cert.pem, key.pem, permissions.p7s, role
//
//   security::IdentityFiles files = security::check_identity("/etc/alongside/pki", "leader");
//   // files.certificate, files.role == "leader", files.not_after_utc == "2027-12-17T17:40:06Z"
//
// Checked (OpenSSL): every file exists and parses; both CA certificates are CA certificates
// within their validity; the identity certificate is within its validity (expired / not yet
// valid named with the date), chains to identity_ca.pem (another CA is named), is not on
// crl.pem (revoked named with the serial and date), and matches key.pem; governance.p7s and
// permissions.p7s are S/MIME documents whose signature verifies against permissions_ca.pem
// (a tampered or foreign-signed document is named); the permissions' grant has the
// certificate's subject and its <validity> holds `now`; role is one of make-pki.sh's roles.

#include <chrono>
#include <stdexcept>
#include <string>

namespace alongside::security {

/// A security file is missing or bad; what() is "<file>: <problem>".
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The checked files of one identity (absolute paths) and what they say.
struct IdentityFiles {
  std::string identity_ca;     ///< <dir>/identity_ca.pem
  std::string permissions_ca;  ///< <dir>/permissions_ca.pem
  std::string governance;      ///< <dir>/governance.p7s
  std::string crl;             ///< <dir>/crl.pem, empty when the file does not exist
  std::string certificate;     ///< <dir>/identities/<identity>/cert.pem
  std::string private_key;     ///< <dir>/identities/<identity>/key.pem
  std::string permissions;     ///< <dir>/identities/<identity>/permissions.p7s
  std::string subject;         ///< the certificate's subject, RFC 2253 ("CN=leader,OU=...")
  std::string role;            ///< identities/<identity>/role: leader, vessel, follower,
                               ///< operator, observer, recorder, traffic or ais
  std::string not_after_utc;   ///< the earlier end of certificate and permissions validity,
                               ///< ISO 8601 UTC ("2027-12-17T17:40:06Z")
};

/// $ALONGSIDE_INSECURE is 1, true, yes or on: the explicit "run without DDS Security" of every
/// Alongside process and of alongside-fleet (docs/security.md).
bool insecure_from_environment();

/// Checks the identity `identity` of the PKI in `dir` at time `now`; throws SecurityError
/// naming the first bad file and what is wrong with it.
IdentityFiles check_identity(
    const std::string& dir, const std::string& identity,
    std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

}  // namespace alongside::security
