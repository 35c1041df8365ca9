#include "common/security/identity.h"

#include <openssl/asn1.h>
#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <openssl/x509v3.h>
#include <tinyxml2.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

namespace alongside::security {
namespace {

namespace fs = std::filesystem;

// unique_ptr with an OpenSSL free function: Ptr<X509, X509_free>.
template <auto Free>
struct Deleter {
  template <typename T>
  void operator()(T* p) const noexcept {
    Free(p);
  }
};
template <typename T, auto Free>
using Ptr = std::unique_ptr<T, Deleter<Free>>;

void free_bio(BIO* b) { BIO_free(b); }
void free_openssl_string(char* s) { OPENSSL_free(s); }

using BioPtr = Ptr<BIO, free_bio>;
using X509Ptr = Ptr<X509, X509_free>;
using CrlPtr = Ptr<X509_CRL, X509_CRL_free>;
using KeyPtr = Ptr<EVP_PKEY, EVP_PKEY_free>;
using Pkcs7Ptr = Ptr<PKCS7, PKCS7_free>;
using StorePtr = Ptr<X509_STORE, X509_STORE_free>;
using StoreCtxPtr = Ptr<X509_STORE_CTX, X509_STORE_CTX_free>;
using BignumPtr = Ptr<BIGNUM, BN_free>;
using OsslStringPtr = Ptr<char, free_openssl_string>;

constexpr std::array<const char*, 8> kRoles = {"leader",   "vessel",   "follower", "operator",
                                               "observer", "recorder", "traffic",  "ais"};

[[noreturn]] void fail(const std::string& file, const std::string& problem) {
  throw SecurityError(file + ": " + problem);
}

// The reasons on OpenSSL's error queue ("digest failure; ..."), emptied; "" when none.
std::string openssl_errors() {
  std::string out;
  const char* data = nullptr;
  int flags = 0;
  while (const unsigned long e = ERR_get_error_all(nullptr, nullptr, nullptr, &data, &flags)) {
    std::array<char, 256> buf{};
    const char* reason = ERR_reason_error_string(e);
    if (reason == nullptr) {
      ERR_error_string_n(e, buf.data(), buf.size());
      reason = buf.data();
    }
    if (!out.empty()) out += "; ";
    out += reason;
    // Detail such as PKCS7_verify's "Verify error: self-signed certificate".
    if ((flags & ERR_TXT_STRING) != 0 && data != nullptr && *data != '\0') {
      out += std::string(" (") + data + ")";
    }
  }
  return out;
}

std::string with_reason(const std::string& text) {
  const std::string reason = openssl_errors();
  return reason.empty() ? text : text + " (" + reason + ")";
}

std::string iso_utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf.data();
}

std::optional<std::time_t> to_time_t(const ASN1_TIME* t) {
  std::tm tm{};
  if (t == nullptr || ASN1_TIME_to_tm(t, &tm) != 1) return std::nullopt;
  return timegm(&tm);
}

std::string asn1_iso(const ASN1_TIME* t) {
  const auto tt = to_time_t(t);
  return tt ? iso_utc(*tt) : std::string("(unreadable time)");
}

// Whole file as a string; the file's existence was checked by need().
std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("not readable (") + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

BioPtr mem_bio(const std::string& data) {
  BioPtr bio(BIO_new_mem_buf(data.data(), static_cast<int>(data.size())));
  if (!bio) throw SecurityError("OpenSSL: out of memory (BIO_new_mem_buf)");
  return bio;
}

std::string bio_string(BIO* bio) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

X509Ptr read_certificate(const std::string& path) {
  const std::string pem = read_file(path);
  const BioPtr bio = mem_bio(pem);
  X509Ptr cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(path, with_reason("not a PEM certificate"));
  return cert;
}

// notBefore <= now <= notAfter, named with the date; `what` is "certificate" or "CA certificate".
void check_validity(const std::string& path, X509* cert, std::time_t now, const char* what) {
  const ASN1_TIME* nb = X509_get0_notBefore(cert);
  const ASN1_TIME* na = X509_get0_notAfter(cert);
  const int before = X509_cmp_time(nb, &now);  // -1: nb <= now, 1: nb > now, 0: error
  const int after = X509_cmp_time(na, &now);   // -1: na <= now
  if (before == 0 || after == 0) fail(path, std::string(what) + " has an unreadable validity");
  if (before > 0) fail(path, std::string(what) + " not valid before " + asn1_iso(nb));
  if (after < 0) fail(path, std::string(what) + " expired on " + asn1_iso(na));
}

X509Ptr read_ca(const std::string& path, std::time_t now) {
  X509Ptr ca = read_certificate(path);
  if (X509_check_ca(ca.get()) != 1) {
    ERR_clear_error();
    fail(path, "not a CA certificate (no basicConstraints CA:TRUE)");
  }
  check_validity(path, ca.get(), now, "CA certificate");
  return ca;
}

StorePtr store_of(X509* ca, std::time_t now) {
  StorePtr store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) {
    throw SecurityError(with_reason("OpenSSL: cannot build a certificate store"));
  }
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now);
  return store;
}

std::string rfc2253(const X509_NAME* name) {
  const BioPtr bio(BIO_new(BIO_s_mem()));
  if (!bio || X509_NAME_print_ex(bio.get(), name, 0, XN_FLAG_RFC2253) < 0) {
    throw SecurityError(with_reason("OpenSSL: cannot print a certificate subject"));
  }
  return bio_string(bio.get());
}

std::string serial_hex(const ASN1_INTEGER* serial) {
  const BignumPtr bn(ASN1_INTEGER_to_BN(serial, nullptr));
  if (!bn) return "(unreadable)";
  const OsslStringPtr hex(BN_bn2hex(bn.get()));
  return hex ? std::string(hex.get()) : std::string("(unreadable)");
}

// The signed content of an S/MIME document (`openssl smime -sign -text`) after its signature is
// verified against `ca` at `now`, text/plain header removed like `openssl smime -verify -text`.
std::string verified_smime(const std::string& path, const std::string& ca_path, X509* ca,
                           std::time_t now) {
  const std::string text = read_file(path);
  const BioPtr in = mem_bio(text);
  BIO* content_raw = nullptr;
  const Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &content_raw));
  const BioPtr content(content_raw);
  if (!p7) fail(path, with_reason("not an S/MIME signed document"));
  if (PKCS7_type_is_signed(p7.get()) == 0) fail(path, "S/MIME document is not signed");
  const StorePtr store = store_of(ca, now);
  const BioPtr out(BIO_new(BIO_s_mem()));
  if (!out) throw SecurityError("OpenSSL: out of memory (BIO_new)");
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    const std::string reason = openssl_errors();
    fail(path, "S/MIME signature does not verify against the permissions CA " + ca_path +
                   " (document tampered or signed by another CA" +
                   (reason.empty() ? std::string() : ": " + reason) + ")");
  }
  return bio_string(out.get());
}

// "OU=a,O=b,CN=c" -> sorted {"CN=c", "O=b", "OU=a"}: attribute types upper-cased, spaces
// around separators dropped, escapes ("\,") kept inside the value; '+' (multi-valued RDN) and
// ',' both separate, so the comparison ignores RDN order.
std::vector<std::string> dn_set(const std::string& dn) {
  std::vector<std::string> parts;
  std::string cur;
  const auto flush = [&] {
    const auto b = cur.find_first_not_of(" \t\r\n");
    const auto e = cur.find_last_not_of(" \t\r\n");
    std::string p = b == std::string::npos ? std::string() : cur.substr(b, e - b + 1);
    cur.clear();
    if (p.empty()) return;
    const auto eq = p.find('=');
    if (eq != std::string::npos) {
      std::string key = p.substr(0, eq);
      std::string value = p.substr(eq + 1);
      while (!key.empty() && key.back() == ' ') key.pop_back();
      value.erase(0, std::min(value.find_first_not_of(' '), value.size()));
      std::transform(key.begin(), key.end(), key.begin(),
                     [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
      p = key + "=" + value;
    }
    parts.push_back(std::move(p));
  };
  for (std::size_t i = 0; i < dn.size(); ++i) {
    const char c = dn[i];
    if (c == '\\' && i + 1 < dn.size()) {
      cur += c;
      cur += dn[++i];
    } else if (c == ',' || c == '+' || c == ';') {
      flush();
    } else {
      cur += c;
    }
  }
  flush();
  std::sort(parts.begin(), parts.end());
  return parts;
}

// "YYYY-MM-DDTHH:MM:SS" (optionally with 'Z'), UTC, as in the DDS Security permissions.
std::optional<std::time_t> parse_iso_utc(std::string s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  const auto e = s.find_last_not_of(" \t\r\n");
  if (b == std::string::npos) return std::nullopt;
  s = s.substr(b, e - b + 1);
  if (!s.empty() && s.back() == 'Z') s.pop_back();
  std::tm tm{};
  int consumed = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &consumed) != 6 ||
      static_cast<std::size_t>(consumed) != s.size()) {
    return std::nullopt;
  }
  if (tm.tm_mon < 1 || tm.tm_mon > 12 || tm.tm_mday < 1 || tm.tm_mday > 31 || tm.tm_hour > 23 ||
      tm.tm_min > 59 || tm.tm_sec > 60) {
    return std::nullopt;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return timegm(&tm);
}

std::string element_text(const tinyxml2::XMLElement* e) {
  const char* t = e != nullptr ? e->GetText() : nullptr;
  std::string s = t != nullptr ? t : "";
  const auto b = s.find_first_not_of(" \t\r\n");
  const auto end = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, end - b + 1);
}

void parse_xml(const std::string& path, const std::string& xml, tinyxml2::XMLDocument& doc,
               const char* what) {
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    const char* err = doc.ErrorStr();
    fail(path, std::string("signed ") + what + " is not well-formed XML (" +
                   (err != nullptr ? err : "parse error") + ")");
  }
}

void check_governance(const std::string& path, const std::string& xml) {
  tinyxml2::XMLDocument doc;
  parse_xml(path, xml, doc, "governance");
  const tinyxml2::XMLElement* dds = doc.FirstChildElement("dds");
  const tinyxml2::XMLElement* rules =
      dds != nullptr ? dds->FirstChildElement("domain_access_rules") : nullptr;
  if (rules == nullptr || rules->FirstChildElement("domain_rule") == nullptr) {
    fail(path, "signed governance has no <dds><domain_access_rules><domain_rule>");
  }
}

// Checks the grant for `subject` and returns the end of its validity.
std::time_t check_permissions(const std::string& path, const std::string& xml,
                              const std::string& subject, std::time_t now) {
  tinyxml2::XMLDocument doc;
  parse_xml(path, xml, doc, "permissions");
  const tinyxml2::XMLElement* dds = doc.FirstChildElement("dds");
  const tinyxml2::XMLElement* perms =
      dds != nullptr ? dds->FirstChildElement("permissions") : nullptr;
  const tinyxml2::XMLElement* first =
      perms != nullptr ? perms->FirstChildElement("grant") : nullptr;
  if (first == nullptr) fail(path, "signed permissions have no <dds><permissions><grant>");
  const auto want = dn_set(subject);
  const tinyxml2::XMLElement* grant = nullptr;
  std::string others;
  for (const auto* g = first; g != nullptr; g = g->NextSiblingElement("grant")) {
    const std::string s = element_text(g->FirstChildElement("subject_name"));
    if (!s.empty() && dn_set(s) == want) {
      grant = g;
      break;
    }
    others += (others.empty() ? "'" : ", '") + s + "'";
  }
  if (grant == nullptr) {
    fail(path, "grant subject " + others + " is not the certificate's subject '" + subject + "'");
  }
  const tinyxml2::XMLElement* validity = grant->FirstChildElement("validity");
  if (validity == nullptr) fail(path, "grant for '" + subject + "' has no <validity>");
  const std::string nb_text = element_text(validity->FirstChildElement("not_before"));
  const std::string na_text = element_text(validity->FirstChildElement("not_after"));
  const auto nb = parse_iso_utc(nb_text);
  const auto na = parse_iso_utc(na_text);
  if (!nb) {
    fail(path, "<validity><not_before> '" + nb_text + "' is not a UTC time YYYY-MM-DDTHH:MM:SS");
  }
  if (!na) {
    fail(path, "<validity><not_after> '" + na_text + "' is not a UTC time YYYY-MM-DDTHH:MM:SS");
  }
  if (now < *nb) {
    fail(path,
         "permissions valid from " + iso_utc(*nb) + " only (not yet at " + iso_utc(now) + ")");
  }
  if (now > *na) fail(path, "permissions expired on " + iso_utc(*na));
  return *na;
}

}  // namespace

bool insecure_from_environment() {
  const char* env = std::getenv("ALONGSIDE_INSECURE");
  if (env == nullptr) return false;
  const std::string v(env);
  return v == "1" || v == "true" || v == "yes" || v == "on";
}

IdentityFiles check_identity(const std::string& dir, const std::string& identity,
                             std::chrono::system_clock::time_point now_tp) {
  ERR_clear_error();
  std::time_t now = std::chrono::system_clock::to_time_t(now_tp);  // X509_cmp_time takes time_t*
  const fs::path root = fs::absolute(dir).lexically_normal();
  std::error_code ec;
  if (!fs::is_directory(root, ec)) fail(root.string(), "missing (no such security directory)");
  if (identity.empty() || identity.find('/') != std::string::npos || identity == "." ||
      identity == "..") {
    fail((root / "identities").string(), "bad identity name '" + identity + "'");
  }
  const fs::path id = root / "identities" / identity;
  if (!fs::is_directory(id, ec)) {
    fail(id.string(),
         "missing (no identity '" + identity + "' in " + (root / "identities").string() + ")");
  }
  const auto need = [](const fs::path& p) {
    std::error_code e;
    const auto st = fs::status(p, e);
    if (!fs::exists(st)) fail(p.string(), "missing");
    if (!fs::is_regular_file(st)) fail(p.string(), "not a regular file");
    std::ifstream probe(p, std::ios::binary);
    if (!probe) fail(p.string(), std::string("not readable (") + std::strerror(errno) + ")");
    return p.string();
  };

  IdentityFiles f;
  f.identity_ca = need(root / "identity_ca.pem");
  f.permissions_ca = need(root / "permissions_ca.pem");
  f.governance = need(root / "governance.p7s");
  if (fs::exists(root / "crl.pem", ec)) f.crl = need(root / "crl.pem");
  f.certificate = need(id / "cert.pem");
  f.private_key = need(id / "key.pem");
  f.permissions = need(id / "permissions.p7s");
  const std::string role_path = need(id / "role");

  // The CAs.
  const X509Ptr identity_ca = read_ca(f.identity_ca, now);
  const X509Ptr permissions_ca = read_ca(f.permissions_ca, now);

  // Governance, signed by the permissions CA.
  check_governance(f.governance,
                   verified_smime(f.governance, f.permissions_ca, permissions_ca.get(), now));

  // The identity certificate: validity, chain to the identity CA, CRL.
  const X509Ptr cert = read_certificate(f.certificate);
  check_validity(f.certificate, cert.get(), now, "certificate");
  {
    const StorePtr store = store_of(identity_ca.get(), now);
    const StoreCtxPtr ctx(X509_STORE_CTX_new());
    if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1) {
      throw SecurityError(with_reason("OpenSSL: cannot build a verification context"));
    }
    if (X509_verify_cert(ctx.get()) != 1) {
      const int err = X509_STORE_CTX_get_error(ctx.get());
      ERR_clear_error();
      fail(f.certificate, "not issued by the identity CA " + f.identity_ca + " (" +
                              X509_verify_cert_error_string(err) + ")");
    }
  }
  if (!f.crl.empty()) {
    const std::string pem = read_file(f.crl);
    const BioPtr bio = mem_bio(pem);
    const CrlPtr crl(PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr));
    if (!crl) fail(f.crl, with_reason("not a PEM certificate revocation list"));
    EVP_PKEY* ca_key = X509_get0_pubkey(identity_ca.get());
    if (X509_NAME_cmp(X509_CRL_get_issuer(crl.get()), X509_get_subject_name(identity_ca.get())) !=
            0 ||
        ca_key == nullptr || X509_CRL_verify(crl.get(), ca_key) != 1) {
      ERR_clear_error();
      fail(f.crl, "not signed by the identity CA " + f.identity_ca);
    }
    const ASN1_TIME* last = X509_CRL_get0_lastUpdate(crl.get());
    const ASN1_TIME* next = X509_CRL_get0_nextUpdate(crl.get());
    if (last != nullptr && X509_cmp_time(last, &now) > 0) {
      fail(f.crl, "CRL not valid before " + asn1_iso(last));
    }
    if (next != nullptr && X509_cmp_time(next, &now) < 0) {
      fail(f.crl, "CRL expired on " + asn1_iso(next) + " (make a new one: make-pki.sh revoke)");
    }
    X509_REVOKED* revoked = nullptr;
    if (X509_CRL_get0_by_cert(crl.get(), &revoked, cert.get()) == 1 && revoked != nullptr) {
      const std::string crl_name = fs::path(f.crl).filename().string();
      fail(f.certificate, "certificate serial " +
                              serial_hex(X509_REVOKED_get0_serialNumber(revoked)) +
                              " is revoked (" + crl_name + ", since " +
                              asn1_iso(X509_REVOKED_get0_revocationDate(revoked)) + ")");
    }
    ERR_clear_error();
  }
  f.subject = rfc2253(X509_get_subject_name(cert.get()));

  // The private key.
  {
    const std::string pem = read_file(f.private_key);
    const BioPtr bio = mem_bio(pem);
    // No passphrase prompt: Fast DDS needs an unencrypted key.
    const KeyPtr key(PEM_read_bio_PrivateKey(
        bio.get(), nullptr, [](char*, int, int, void*) { return 0; }, nullptr));
    if (!key) fail(f.private_key, with_reason("not an unencrypted PEM private key"));
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      fail(f.private_key, "private key does not match certificate " + f.certificate);
    }
  }

  // Permissions, signed by the permissions CA, for this subject, valid now.
  const std::time_t perm_end = check_permissions(
      f.permissions, verified_smime(f.permissions, f.permissions_ca, permissions_ca.get(), now),
      f.subject, now);

  // Role.
  {
    std::istringstream in(read_file(role_path));
    std::string role;
    in >> role;
    if (std::find(kRoles.begin(), kRoles.end(), role) == kRoles.end()) {
      std::string known;
      for (const char* r : kRoles) known += (known.empty() ? "" : ", ") + std::string(r);
      fail(role_path, (role.empty() ? std::string("empty role") : "unknown role '" + role + "'") +
                          " (known: " + known + ")");
    }
    // The role file is not signed: the certificate's OU (which the CA signed, and which
    // make-pki.sh sets to the role) must say the same, so that editing the file cannot turn an
    // observer into an operator (the console trusts the role).
    std::string cert_role;
    for (const std::string& part : dn_set(f.subject)) {
      if (part.rfind("OU=", 0) == 0) cert_role = part.substr(3);
    }
    if (cert_role != role) {
      fail(role_path, "role '" + role + "' is not the certificate's role (OU) '" + cert_role +
                          "' in " + f.certificate);
    }
    f.role = role;
  }

  const auto cert_end = to_time_t(X509_get0_notAfter(cert.get()));
  f.not_after_utc = iso_utc(cert_end ? std::min(*cert_end, perm_end) : perm_end);
  ERR_clear_error();
  return f;
}

}  // namespace alongside::security
