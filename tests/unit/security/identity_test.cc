// security::check_identity on real PKIs made by deploy/security/make-pki.sh (issue 9): a good
// identity passes with its role, subject and paths; every bad file is named with its problem.
// One PKI (plus a second, foreign one) per test process; each test works on its own copy.

#include "common/security/identity.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace alongside::security {
namespace {

namespace fs = std::filesystem;
using std::chrono::hours;
using std::chrono::system_clock;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

// Replaces the first `from` in file `p` by `to`; false when `from` is not there.
bool replace_in(const fs::path& p, const std::string& from, const std::string& to) {
  std::string text = read(p);
  const auto at = text.find(from);
  if (at == std::string::npos) return false;
  text.replace(at, from.size(), to);
  write(p, text);
  return true;
}

// Text between <tag> and </tag> in file `p`.
std::string element(const fs::path& p, const std::string& tag) {
  const std::string text = read(p);
  const auto b = text.find("<" + tag + ">");
  const auto e = text.find("</" + tag + ">");
  if (b == std::string::npos || e == std::string::npos) return {};
  const auto start = b + tag.size() + 2;
  return text.substr(start, e - start);
}

std::string iso(system_clock::time_point t, bool zone) {
  const std::time_t tt = system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), zone ? "%Y-%m-%dT%H:%M:%SZ" : "%Y-%m-%dT%H:%M:%S", &tm);
  return buf.data();
}

int run(const std::string& cmd) { return std::system(cmd.c_str()); }

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// The SecurityError of check_identity, or "(no error)".
std::string error_of(const fs::path& dir, const std::string& identity,
                     system_clock::time_point now = system_clock::now()) {
  try {
    check_identity(dir.string(), identity, now);
  } catch (const SecurityError& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_NAMED(message, file, phrase)                                  \
  do {                                                                       \
    const std::string m_ = (message);                                        \
    EXPECT_EQ(m_.rfind((file).string() + ": ", 0), 0u) << "message: " << m_; \
    EXPECT_NE(m_.find(phrase), std::string::npos) << "message: " << m_;      \
  } while (false)

class IdentityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string tmpl = (fs::temp_directory_path() / "alongside_identity_test.XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) {
      setup_error_ = "mkdtemp failed";
      return;
    }
    base_ = tmpl;
    pki_ = base_ / "pki";
    other_ = base_ / "other";
    const fs::path log = base_ / "make-pki.log";
    const std::string pki = std::string("bash '") + ALONGSIDE_MAKE_PKI + "' ";
    const std::vector<std::string> steps = {
        "init " + q(pki_),
        "issue " + q(pki_) + " leader leader --mmsi 257000001",  // serial 1000
        "issue " + q(pki_) + " vessel vessel --mmsi 257000002",  // 1001
        "issue " + q(pki_) +
            " expired leader --mmsi 257000001 --start 20240101000000Z --end "
            "20250101000000Z",  // 1002
        "issue " + q(pki_) +
            " future leader --mmsi 257000001 --start 20300101000000Z --end "
            "20310101000000Z",                     // 1003
        "issue " + q(pki_) + " revoked observer",  // 1004
        "revoke " + q(pki_) + " revoked",
        "init " + q(other_),
        "issue " + q(other_) + " leader leader --mmsi 257000001",
    };
    for (const auto& step : steps) {
      if (run(pki + step + " >>" + q(log) + " 2>&1") != 0) {
        setup_error_ = "make-pki.sh " + step + " failed:\n" + read(log);
        return;
      }
    }
  }

  static void TearDownTestSuite() {
    std::error_code ec;
    if (!base_.empty()) fs::remove_all(base_, ec);
  }

  void SetUp() override {
    ASSERT_TRUE(setup_error_.empty()) << setup_error_;
    dir_ = copy_pki(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }

  // A fresh copy of the suite's PKI to spoil.
  static fs::path copy_pki(const std::string& name) {
    const fs::path dir = base_ / ("case_" + name);
    fs::remove_all(dir);
    fs::copy(pki_, dir, fs::copy_options::recursive);
    return dir;
  }

  // Signs `xml` with the copy's permissions CA into `p7s`, as make-pki.sh does.
  void sign(const fs::path& xml, const fs::path& p7s) const {
    ASSERT_EQ(run("openssl smime -sign -in " + q(xml) + " -text -out " + q(p7s) + " -signer " +
                  q(dir_ / "ca/permissions_ca.pem") + " -inkey " +
                  q(dir_ / "ca/permissions_ca.key") + " -outform SMIME"),
              0);
  }

  fs::path leader(const std::string& file) const { return dir_ / "identities/leader" / file; }

  static inline fs::path base_;
  static inline fs::path pki_;
  static inline fs::path other_;
  static inline std::string setup_error_;
  fs::path dir_;
};

TEST_F(IdentityTest, GoodIdentityPasses) {
  const IdentityFiles f = check_identity(dir_.string(), "leader");
  EXPECT_EQ(f.role, "leader");
  EXPECT_EQ(f.subject, "OU=leader,O=Alongside,CN=leader");
  EXPECT_EQ(f.subject, element(leader("permissions.xml"), "subject_name"));
  EXPECT_EQ(f.identity_ca, (dir_ / "identity_ca.pem").string());
  EXPECT_EQ(f.permissions_ca, (dir_ / "permissions_ca.pem").string());
  EXPECT_EQ(f.governance, (dir_ / "governance.p7s").string());
  EXPECT_EQ(f.crl, (dir_ / "crl.pem").string());
  EXPECT_EQ(f.certificate, leader("cert.pem").string());
  EXPECT_EQ(f.private_key, leader("key.pem").string());
  EXPECT_EQ(f.permissions, leader("permissions.p7s").string());
  // make-pki.sh gives the permissions the certificate's validity: both ends agree.
  EXPECT_EQ(f.not_after_utc, element(leader("permissions.xml"), "not_after") + "Z");

  const IdentityFiles v = check_identity(dir_.string(), "vessel");
  EXPECT_EQ(v.role, "vessel");
  EXPECT_EQ(v.subject, "OU=vessel,O=Alongside,CN=vessel");
}

TEST_F(IdentityTest, RelativeDirGivesAbsolutePaths) {
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_.parent_path());
  const IdentityFiles f = check_identity(dir_.filename().string(), "leader");
  fs::current_path(cwd);
  EXPECT_EQ(f.certificate, leader("cert.pem").string());
}

TEST_F(IdentityTest, NotAfterIsTheEarlierOfCertificateAndPermissions) {
  const std::string end = iso(system_clock::now() + hours(24 * 30), false);
  ASSERT_TRUE(replace_in(leader("permissions.xml"),
                         "<not_after>" + element(leader("permissions.xml"), "not_after"),
                         "<not_after>" + end));
  sign(leader("permissions.xml"), leader("permissions.p7s"));
  EXPECT_EQ(check_identity(dir_.string(), "leader").not_after_utc, end + "Z");
}

TEST_F(IdentityTest, NoCrlIsAccepted) {
  fs::remove(dir_ / "crl.pem");
  EXPECT_EQ(check_identity(dir_.string(), "leader").crl, "");
}

TEST_F(IdentityTest, MissingFileIsNamed) {
  int n = 0;
  for (const std::string rel : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s",
                                "identities/leader/cert.pem", "identities/leader/key.pem",
                                "identities/leader/permissions.p7s", "identities/leader/role"}) {
    SCOPED_TRACE(rel);
    const fs::path dir = copy_pki("missing_" + std::to_string(n++));
    ASSERT_TRUE(fs::remove(dir / rel));
    const std::string m = error_of(dir, "leader");
    EXPECT_EQ(m, (dir / rel).string() + ": missing");
  }
}

TEST_F(IdentityTest, MissingIdentityOrDirectoryIsNamed) {
  EXPECT_NAMED(error_of(dir_, "nobody"), dir_ / "identities/nobody", "missing (no identity");
  EXPECT_NAMED(error_of(dir_ / "nowhere", "leader"), dir_ / "nowhere", "missing");
}

TEST_F(IdentityTest, GarbageCertificateIsNamed) {
  write(leader("cert.pem"), "not a certificate\n");
  EXPECT_NAMED(error_of(dir_, "leader"), leader("cert.pem"), "not a PEM certificate");
}

TEST_F(IdentityTest, IdentityCaThatIsNoCaIsNamed) {
  fs::copy_file(leader("cert.pem"), dir_ / "identity_ca.pem", fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), dir_ / "identity_ca.pem", "not a CA certificate");
}

TEST_F(IdentityTest, ExpiredCertificateIsNamedWithDate) {
  EXPECT_NAMED(error_of(dir_, "expired"), dir_ / "identities/expired/cert.pem",
               "certificate expired on 2025-01-01T00:00:00Z");
}

TEST_F(IdentityTest, NotYetValidCertificateIsNamedWithDate) {
  EXPECT_NAMED(error_of(dir_, "future"), dir_ / "identities/future/cert.pem",
               "certificate not valid before 2030-01-01T00:00:00Z");
}

TEST_F(IdentityTest, CheckedAtTheGivenTime) {
  const std::string end = element(leader("permissions.xml"), "not_after");
  EXPECT_NAMED(error_of(dir_, "leader", system_clock::now() + hours(24 * 400)), leader("cert.pem"),
               "certificate expired on " + end + "Z");
  // The CAs are valid for ten years.
  EXPECT_NAMED(error_of(dir_, "leader", system_clock::now() + hours(24 * 365 * 11)),
               dir_ / "identity_ca.pem", "CA certificate expired on ");
  // The "future" identity passes in 2030.
  const auto in_2030 = system_clock::from_time_t(1893456000 + 3600);  // 2030-01-01T01:00:00Z
  const std::string m = error_of(dir_, "future", in_2030);
  EXPECT_EQ(m, "(no error)");
}

TEST_F(IdentityTest, CertificateOfAnotherCaIsNamed) {
  fs::copy(other_ / "identities/leader", dir_ / "identities/intruder", fs::copy_options::recursive);
  EXPECT_NAMED(error_of(dir_, "intruder"), dir_ / "identities/intruder/cert.pem",
               "not issued by the identity CA " + (dir_ / "identity_ca.pem").string() +
                   " (unable to get local issuer certificate)");
}

TEST_F(IdentityTest, RevokedCertificateIsNamed) {
  EXPECT_NAMED(error_of(dir_, "revoked"), dir_ / "identities/revoked/cert.pem",
               "certificate serial 1004 is revoked (crl.pem, since 20");
  // Without the CRL the same certificate passes: the CRL is what refuses it.
  fs::remove(dir_ / "crl.pem");
  EXPECT_EQ(error_of(dir_, "revoked"), "(no error)");
}

TEST_F(IdentityTest, CrlOfAnotherCaIsNamed) {
  fs::copy_file(other_ / "crl.pem", dir_ / "crl.pem", fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), dir_ / "crl.pem",
               "not signed by the identity CA " + (dir_ / "identity_ca.pem").string());
}

TEST_F(IdentityTest, KeyOfAnotherIdentityIsNamed) {
  fs::copy_file(dir_ / "identities/vessel/key.pem", leader("key.pem"),
                fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), leader("key.pem"),
               "private key does not match certificate " + leader("cert.pem").string());
}

TEST_F(IdentityTest, TamperedGovernanceIsNamed) {
  ASSERT_TRUE(replace_in(dir_ / "governance.p7s", "<discovery_protection_kind>ENCRYPT",
                         "<discovery_protection_kind>NONE"));
  EXPECT_NAMED(error_of(dir_, "leader"), dir_ / "governance.p7s",
               "S/MIME signature does not verify against the permissions CA " +
                   (dir_ / "permissions_ca.pem").string() +
                   " (document tampered or signed by another CA");
}

TEST_F(IdentityTest, GovernanceOfAnotherCaIsNamed) {
  fs::copy_file(other_ / "governance.p7s", dir_ / "governance.p7s",
                fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), dir_ / "governance.p7s",
               "S/MIME signature does not verify against the permissions CA");
}

TEST_F(IdentityTest, GovernanceNotSmimeIsNamed) {
  fs::copy_file(dir_ / "governance.xml", dir_ / "governance.p7s",
                fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), dir_ / "governance.p7s", "not an S/MIME signed document");
}

TEST_F(IdentityTest, GovernanceWithoutDomainRuleIsNamed) {
  const fs::path xml = dir_ / "governance.xml";
  ASSERT_TRUE(replace_in(xml, "<domain_rule>", "<domain_rules>"));
  ASSERT_TRUE(replace_in(xml, "</domain_rule>", "</domain_rules>"));
  sign(xml, dir_ / "governance.p7s");
  EXPECT_NAMED(error_of(dir_, "leader"), dir_ / "governance.p7s",
               "has no <dds><domain_access_rules><domain_rule>");
}

TEST_F(IdentityTest, TamperedPermissionsAreNamed) {
  ASSERT_TRUE(replace_in(leader("permissions.p7s"), "<default>DENY", "<default>ALLOW"));
  EXPECT_NAMED(error_of(dir_, "leader"), leader("permissions.p7s"),
               "S/MIME signature does not verify against the permissions CA " +
                   (dir_ / "permissions_ca.pem").string());
}

TEST_F(IdentityTest, PermissionsOfAnotherPermissionsCaAreNamed) {
  fs::copy_file(other_ / "identities/leader/permissions.p7s", leader("permissions.p7s"),
                fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), leader("permissions.p7s"),
               "S/MIME signature does not verify against the permissions CA " +
                   (dir_ / "permissions_ca.pem").string());
}

TEST_F(IdentityTest, PermissionsOfAnotherIdentityAreNamed) {
  fs::copy_file(dir_ / "identities/vessel/permissions.p7s", leader("permissions.p7s"),
                fs::copy_options::overwrite_existing);
  EXPECT_NAMED(error_of(dir_, "leader"), leader("permissions.p7s"),
               "grant subject 'OU=vessel,O=Alongside,CN=vessel' is not the certificate's subject "
               "'OU=leader,O=Alongside,CN=leader'");
}

TEST_F(IdentityTest, PermissionsSubjectInAnotherRdnOrderIsAccepted) {
  ASSERT_TRUE(replace_in(leader("permissions.xml"), "OU=leader,O=Alongside,CN=leader",
                         "CN=leader, O=Alongside, OU=leader"));
  sign(leader("permissions.xml"), leader("permissions.p7s"));
  EXPECT_EQ(error_of(dir_, "leader"), "(no error)");
}

TEST_F(IdentityTest, ExpiredPermissionsAreNamed) {
  const auto now = system_clock::now();
  const std::string end = iso(now + hours(24), false);
  ASSERT_TRUE(replace_in(leader("permissions.xml"),
                         "<not_after>" + element(leader("permissions.xml"), "not_after"),
                         "<not_after>" + end));
  sign(leader("permissions.xml"), leader("permissions.p7s"));
  EXPECT_EQ(error_of(dir_, "leader", now), "(no error)");
  // Two days on the certificate is still valid, the permissions are not.
  EXPECT_NAMED(error_of(dir_, "leader", now + hours(48)), leader("permissions.p7s"),
               "permissions expired on " + end + "Z");
}

TEST_F(IdentityTest, NotYetValidPermissionsAreNamed) {
  const auto now = system_clock::now();
  const std::string start = iso(now + hours(24), false);
  ASSERT_TRUE(replace_in(leader("permissions.xml"),
                         "<not_before>" + element(leader("permissions.xml"), "not_before"),
                         "<not_before>" + start));
  sign(leader("permissions.xml"), leader("permissions.p7s"));
  EXPECT_NAMED(error_of(dir_, "leader", now), leader("permissions.p7s"),
               "permissions valid from " + start + "Z only");
}

TEST_F(IdentityTest, UnknownRoleIsNamed) {
  write(leader("role"), "captain\n");
  EXPECT_NAMED(error_of(dir_, "leader"), leader("role"), "unknown role 'captain'");
}

// The role file is not signed: a role other than the certificate's OU (an observer made
// operator by editing the file) is refused.
TEST_F(IdentityTest, RoleOtherThanTheCertificatesIsNamed) {
  write(leader("role"), "operator\n");
  EXPECT_NAMED(error_of(dir_, "leader"), leader("role"),
               "role 'operator' is not the certificate's role (OU) 'leader'");
}

}  // namespace
}  // namespace alongside::security
