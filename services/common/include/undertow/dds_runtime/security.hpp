#pragma once
// DDS-Security for a service's participant (docs/operations.md section 2): the builtin plugins of
// Fast DDS 2.9 (PKI-DH authentication, Access-Permissions access control,
// AES-GCM-GMAC cryptography), configured from six files:
//
//   identity_ca     X.509 CA (PEM) that signs every participant's identity certificate
//   certificate     this participant's identity certificate (PEM), signed by identity_ca
//   private_key     its private key (PEM, unencrypted)
//   permissions_ca  X.509 CA (PEM) that signs governance and permissions documents
//   governance      S/MIME-signed governance XML (domain and topic protection)
//   permissions     S/MIME-signed permissions XML with a grant for certificate's subject
//
// Fast DDS only *logs* most problems with these (and then fails to create the
// participant, or creates one that silently never authenticates), so
// validateSecurityFiles() checks them first with OpenSSL and throws
// SecurityError naming the file and what is wrong: missing/unreadable,
// not PEM, expired or not yet valid, not signed by the identity CA, key not
// matching the certificate, document not S/MIME or not signed by the
// permissions CA, governance not covering the domain, no (valid) grant for
// the certificate's subject in the permissions.
//
// PKI directory layout (deploy/security/make_pki.sh), identity = service name:
//   identity_ca.pem  <id>_cert.pem  <id>_key.pem  permissions_ca.pem
//   governance.p7s   <id>_permissions.p7s

#include <stdexcept>
#include <string>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}  // namespace eprosima::fastdds::dds

namespace undertow::dds {

/// A security file is missing or invalid, or Fast DDS refused the security
/// configuration. The message names the file. Services exit with code 2.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SecurityOptions {
  bool enabled = false;
  std::string identity_ca;
  std::string certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;
  std::string permissions;
};

/// The six files of `identity` in a PKI directory laid out as above.
SecurityOptions securityFromDir(const std::string& dir, const std::string& identity);

/// Checks the files as described above for a participant on `domain_id`;
/// throws SecurityError naming the first bad file. No-op when disabled.
void validateSecurityFiles(const SecurityOptions& s, int domain_id);

/// Sets the dds.sec.* properties of the three builtin plugins on `qos`
/// (replacing any the participant profile had). No-op when disabled.
void applySecurity(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityOptions& s);

/// The authentication handshake carries the certificate and the signed
/// permissions in one best-effort message that Fast DDS 2.9 does not fragment:
/// throws SecurityError (naming `where`, the participant's profile file) when
/// a transport of `qos` has a maxMessageSize below their size + 1 KiB. No-op
/// when disabled.
void checkHandshakeFits(const eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityOptions& s,
                        const std::string& where);

/// The subject of a PEM certificate in RFC 2253 form, as Fast DDS compares it
/// with a grant's subject_name (e.g. "CN=gateway,O=undertow"). Throws SecurityError.
std::string certificateSubject(const std::string& cert_file);

}  // namespace undertow::dds
