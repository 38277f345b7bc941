#include "undertow/dds_runtime/security.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <vector>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <tinyxml2.h>

namespace undertow::dds {

namespace {

namespace fs = std::filesystem;

struct BioFree { void operator()(BIO* b) const { BIO_free_all(b); } };
struct X509Free { void operator()(X509* x) const { X509_free(x); } };
struct KeyFree { void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); } };
struct StoreFree { void operator()(X509_STORE* s) const { X509_STORE_free(s); } };
struct StoreCtxFree { void operator()(X509_STORE_CTX* c) const { X509_STORE_CTX_free(c); } };
struct Pkcs7Free { void operator()(PKCS7* p) const { PKCS7_free(p); } };
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;

[[noreturn]] void fail(const std::string& role, const std::string& file, const std::string& what) {
  throw SecurityError("DDS security: " + role + " '" + file + "': " + what);
}

/// The last OpenSSL error(s) as text (clears the queue).
std::string sslError() {
  std::string out;
  for (unsigned long e = ERR_get_error(); e != 0; e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? "no OpenSSL detail" : out;
}

Bio openFile(const std::string& role, const std::string& file) {
  if (file.empty()) throw SecurityError("DDS security: " + role + ": no file given");
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) fail(role, file, "not found or not a regular file");
  ERR_clear_error();
  Bio bio(BIO_new_file(file.c_str(), "r"));
  if (!bio) fail(role, file, "cannot be opened (" + sslError() + ")");
  return bio;
}

std::string timeText(const ASN1_TIME* t) {
  Bio mem(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(mem.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(mem.get(), &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string("?");
}

Cert loadCert(const std::string& role, const std::string& file) {
  Bio bio = openFile(role, file);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(role, file, "not a PEM X.509 certificate (" + sslError() + ")");
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) <= 0) {
    fail(role, file, "expired (not valid after " + timeText(X509_get0_notAfter(cert.get())) + ")");
  }
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) >= 0) {
    fail(role, file, "not yet valid (not valid before " + timeText(X509_get0_notBefore(cert.get())) + ")");
  }
  return cert;
}

std::string subjectOf(X509* cert) {
  Bio mem(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(mem.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB);
  char* data = nullptr;
  const long n = BIO_get_mem_data(mem.get(), &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

Store storeWith(X509* ca) {
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) throw SecurityError("DDS security: OpenSSL: " + sslError());
  return store;
}

/// The signed content of an S/MIME document verified against `ca`.
std::string verifiedContent(const std::string& role, const std::string& file, X509* ca, const std::string& ca_file) {
  Bio bio = openFile(role, file);
  BIO* indata_raw = nullptr;
  ERR_clear_error();
  std::unique_ptr<PKCS7, Pkcs7Free> p7(SMIME_read_PKCS7(bio.get(), &indata_raw));
  Bio indata(indata_raw);
  if (!p7) fail(role, file, "not an S/MIME signed document (unsigned XML? sign it with `openssl smime -sign -text`; " + sslError() + ")");
  Store store = storeWith(ca);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), indata.get(), out.get(), PKCS7_TEXT) != 1) {
    fail(role, file, "signature does not verify against permissions CA '" + ca_file + "' (" + sslError() + ")");
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

std::string text(const tinyxml2::XMLElement* e) { return (e && e->GetText()) ? e->GetText() : ""; }

bool domainInSet(const tinyxml2::XMLElement* domains, int domain_id) {
  if (domains == nullptr) return false;
  for (auto* e = domains->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string name = e->Name();
    if (name == "id" && std::atoi(text(e).c_str()) == domain_id) return true;
    if (name == "id_range") {
      const auto* mn = e->FirstChildElement("min");
      const auto* mx = e->FirstChildElement("max");
      const int lo = mn ? std::atoi(text(mn).c_str()) : 0;
      const int hi = mx ? std::atoi(text(mx).c_str()) : 232;
      if (domain_id >= lo && domain_id <= hi) return true;
    }
  }
  return false;
}

tinyxml2::XMLElement* parseDds(const std::string& role, const std::string& file, const std::string& content,
                               tinyxml2::XMLDocument& doc) {
  if (doc.Parse(content.data(), content.size()) != tinyxml2::XML_SUCCESS) {
    fail(role, file, "signed content is not XML (line " + std::to_string(doc.ErrorLineNum()) + ": " +
                         (doc.ErrorStr() ? doc.ErrorStr() : "?") + ")");
  }
  tinyxml2::XMLElement* root = doc.RootElement();
  if (root == nullptr || std::string(root->Name()) != "dds") fail(role, file, "root element is not <dds>");
  return root;
}

/// Trimmed "type=value" components of an RFC 2253 name.
std::vector<std::string> nameParts(const std::string& name) {
  std::vector<std::string> parts;
  std::string cur;
  auto flush = [&] {
    std::string out;
    bool in_value = false;
    for (char c : cur) {
      if (c == '=' && !in_value) {
        while (!out.empty() && out.back() == ' ') out.pop_back();
        out += c;
        in_value = true;
        continue;
      }
      if (c == ' ' && (out.empty() || out.back() == '=')) continue;
      out += c;
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    parts.push_back(out);
    cur.clear();
  };
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] == '\\' && i + 1 < name.size()) {
      cur += name[i];
      cur += name[++i];
    } else if (name[i] == ',') {
      flush();
    } else {
      cur += name[i];
    }
  }
  flush();
  return parts;
}

/// "YYYY-MM-DDThh:mm:ss" (UTC) -> time_t, or -1.
std::time_t parseXmlTime(const std::string& s) {
  std::tm tm{};
  if (std::sscanf(s.c_str(), "%d-%d-%dT%d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
                  &tm.tm_sec) != 6) {
    return -1;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return timegm(&tm);
}

}  // namespace

SecurityOptions securityFromDir(const std::string& dir, const std::string& identity) {
  SecurityOptions s;
  s.enabled = true;
  const fs::path d(dir);
  s.identity_ca = (d / "identity_ca.pem").string();
  s.certificate = (d / (identity + "_cert.pem")).string();
  s.private_key = (d / (identity + "_key.pem")).string();
  s.permissions_ca = (d / "permissions_ca.pem").string();
  s.governance = (d / "governance.p7s").string();
  s.permissions = (d / (identity + "_permissions.p7s")).string();
  return s;
}

void checkHandshakeFits(const eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityOptions& s,
                        const std::string& where) {
  if (!s.enabled) return;
  std::error_code ec;
  const auto cert = fs::file_size(s.certificate, ec);
  const auto perm = ec ? 0 : fs::file_size(s.permissions, ec);
  if (ec) return;  // validateSecurityFiles reports missing files
  const std::uintmax_t needed = cert + perm + 1024;
  for (const auto& t : qos.transport().user_transports) {
    if (t && t->max_message_size() < needed) {
      throw SecurityError("DDS security: participant profile in '" + where + "': a transport's maxMessageSize " +
                          std::to_string(t->max_message_size()) + " B is below the " + std::to_string(needed) +
                          " B the authentication handshake needs (certificate '" + s.certificate +
                          "' + permissions '" + s.permissions + "' + 1 KiB; Fast DDS does not fragment it): "
                          "raise maxMessageSize (e.g. 8192) for secure deployments");
    }
  }
}

std::string certificateSubject(const std::string& cert_file) {
  Cert cert = loadCert("identity certificate", cert_file);
  return subjectOf(cert.get());
}

void validateSecurityFiles(const SecurityOptions& s, int domain_id) {
  if (!s.enabled) return;
  // Identity: CA, certificate chained to it, matching private key.
  Cert identity_ca = loadCert("identity CA", s.identity_ca);
  Cert cert = loadCert("identity certificate", s.certificate);
  {
    Store store = storeWith(identity_ca.get());
    std::unique_ptr<X509_STORE_CTX, StoreCtxFree> ctx(X509_STORE_CTX_new());
    if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1) {
      throw SecurityError("DDS security: OpenSSL: " + sslError());
    }
    if (X509_verify_cert(ctx.get()) != 1) {
      fail("identity certificate", s.certificate,
           std::string("not signed by identity CA '") + s.identity_ca +
               "' (" + X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())) + ")");
    }
  }
  {
    Bio bio = openFile("private key", s.private_key);
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail("private key", s.private_key, "not an unencrypted PEM private key (" + sslError() + ")");
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      fail("private key", s.private_key, "does not match identity certificate '" + s.certificate + "'");
    }
  }
  // Access control: both documents signed by the permissions CA.
  Cert perm_ca = loadCert("permissions CA", s.permissions_ca);
  {
    const std::string content = verifiedContent("governance", s.governance, perm_ca.get(), s.permissions_ca);
    tinyxml2::XMLDocument doc;
    auto* root = parseDds("governance", s.governance, content, doc);
    auto* rules = root->FirstChildElement("domain_access_rules");
    if (rules == nullptr) fail("governance", s.governance, "no <domain_access_rules>");
    bool covered = false;
    for (auto* r = rules->FirstChildElement("domain_rule"); r && !covered; r = r->NextSiblingElement("domain_rule")) {
      covered = domainInSet(r->FirstChildElement("domains"), domain_id);
    }
    if (!covered) fail("governance", s.governance, "no domain_rule covers domain " + std::to_string(domain_id));
  }
  {
    const std::string content = verifiedContent("permissions", s.permissions, perm_ca.get(), s.permissions_ca);
    tinyxml2::XMLDocument doc;
    auto* root = parseDds("permissions", s.permissions, content, doc);
    auto* perms = root->FirstChildElement("permissions");
    if (perms == nullptr) fail("permissions", s.permissions, "no <permissions>");
    const std::string subject = subjectOf(cert.get());
    const auto want = nameParts(subject);
    std::string seen;
    for (auto* g = perms->FirstChildElement("grant"); g; g = g->NextSiblingElement("grant")) {
      const std::string sn = text(g->FirstChildElement("subject_name"));
      if (!seen.empty()) seen += "; ";
      seen += "'" + sn + "'";
      if (nameParts(sn) != want) continue;
      const auto* validity = g->FirstChildElement("validity");
      const std::time_t nb = parseXmlTime(text(validity ? validity->FirstChildElement("not_before") : nullptr));
      const std::time_t na = parseXmlTime(text(validity ? validity->FirstChildElement("not_after") : nullptr));
      const std::time_t now = std::time(nullptr);
      if (nb < 0 || na < 0) fail("permissions", s.permissions, "grant for '" + subject + "' has no valid <validity> dates");
      if (now < nb || now > na) {
        fail("permissions", s.permissions, "grant for '" + subject + "' is not valid now (" +
                                               text(validity->FirstChildElement("not_before")) + " .. " +
                                               text(validity->FirstChildElement("not_after")) + ")");
      }
      return;  // valid grant for this identity
    }
    fail("permissions", s.permissions, "no grant for the subject '" + subject + "' of identity certificate '" +
                                           s.certificate + "' (subject names in the document: " +
                                           (seen.empty() ? "none" : seen) + ")");
  }
}

void applySecurity(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityOptions& s) {
  if (!s.enabled) return;
  auto uri = [](const std::string& f) {
    std::error_code ec;
    const fs::path abs = fs::absolute(f, ec);
    return "file://" + (ec ? f : abs.lexically_normal().string());
  };
  const std::vector<std::pair<std::string, std::string>> props{
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri(s.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(s.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(s.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(s.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri(s.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", uri(s.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  auto& list = qos.properties().properties();
  for (const auto& [name, value] : props) {
    bool replaced = false;
    for (auto& p : list) {
      if (p.name() == name) {
        p.value(value);
        replaced = true;
      }
    }
    if (!replaced) list.emplace_back(name, value);
  }
}

}  // namespace undertow::dds
