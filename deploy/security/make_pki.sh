#!/usr/bin/env bash
# Creates a TEST public-key infrastructure for undertow's DDS-Security with
# openssl only (Debian's openssl 3.0); see deploy/security/README.md.
#
#   deploy/security/make_pki.sh [--org NAME] [--days N] [--force] OUTDIR
#
# OUTDIR gets (identity = service or test participant name):
#   identity_ca.pem, identity_ca_key.pem        CA signing the identity certificates
#   permissions_ca.pem, permissions_ca_key.pem  CA signing governance and permissions
#   <id>_cert.pem, <id>_key.pem                 identity certificate (subject CN=<id>,O=<org>) and key
#   governance.xml -> governance.p7s            discovery/liveliness/RTPS protection ENCRYPT,
#                                               topics ut/* encrypted, read/write access control
#   <id>_permissions.xml -> <id>_permissions.p7s  what <id> may publish and subscribe
# Keys are ECDSA P-256 (unencrypted: services start unattended; keep OUTDIR 0700).
# Identities: the five services, the operator CLI "operator" (may publish
# campaign commands: e-stop, stop, resume; reads the status topics) and the
# test participant "monitor" (reads joint state, heartbeats, results and
# reports; may publish heartbeats only).
# Running it twice gives two unrelated CAs (the tests use that for "another CA").
set -euo pipefail

org=undertow
days=3650
force=0
while [ $# -gt 1 ]; do
  case "$1" in
    --org) org="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --force) force=1; shift ;;
    *) echo "make_pki.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ $# -eq 1 ] || { echo "usage: make_pki.sh [--org NAME] [--days N] [--force] OUTDIR" >&2; exit 2; }
out="$1"
case "$days" in ''|*[!0-9]*) echo "make_pki.sh: --days needs a positive integer" >&2; exit 2 ;; esac
command -v openssl >/dev/null || { echo "make_pki.sh: openssl not found (apt-get install openssl)" >&2; exit 2; }
if [ -e "$out/identity_ca.pem" ] && [ "$force" != 1 ]; then
  echo "make_pki.sh: $out already holds a PKI (use --force to replace it)" >&2
  exit 2
fi
mkdir -p "$out"
chmod 700 "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# --- topic permissions, derived from the writers/readers in services/*/ ------
# Every service publishes ut/heartbeat and may watch the others' heartbeats.
declare -A PUB SUB
PUB[gateway]="ut/trial_result ut/joint_state ut/heartbeat"
SUB[gateway]="ut/trial_request ut/campaign_command ut/heartbeat"
PUB[learning]="ut/trial_request ut/learned_pattern ut/heartbeat"
SUB[learning]="ut/trial_result ut/campaign_command ut/refinement_request ut/heartbeat"
PUB[synthesis]="ut/signature ut/torque_pattern ut/heartbeat"
SUB[synthesis]="ut/learned_pattern ut/synthesis_request ut/signature_request ut/heartbeat"
PUB[planner]="ut/plan ut/heartbeat"
SUB[planner]="ut/signature ut/plan_request ut/heartbeat"
PUB[supervisor]="ut/campaign_command ut/campaign_report ut/trial_request ut/refinement_request ut/signature_request ut/heartbeat"
SUB[supervisor]="ut/learned_pattern ut/signature ut/plan ut/trial_result ut/campaign_command ut/campaign_report ut/heartbeat"
PUB[monitor]="ut/heartbeat"
SUB[monitor]="ut/joint_state ut/heartbeat ut/trial_result ut/campaign_report"
# The operator CLI (`undertow`): e-stop, stop and resume (ut/campaign_command),
# and everything `undertow status` / `echo` shows.
PUB[operator]="ut/campaign_command ut/heartbeat"
SUB[operator]="ut/joint_state ut/heartbeat ut/trial_result ut/campaign_report ut/plan ut/campaign_command"
identities="gateway learning synthesis planner supervisor monitor operator"

now_xml="$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)"  # a day back: clock skew between hosts
end_xml="$(date -u -d "+${days} days" +%Y-%m-%dT%H:%M:%S)"

ca() {  # name, subject CN
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/$1_key.pem" 2>/dev/null
  openssl req -x509 -new -key "$out/$1_key.pem" -sha256 -days "$days" -subj "/O=$org/CN=$2" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$out/$1.pem"
}
ca identity_ca "$org identity CA"
ca permissions_ca "$org permissions CA"

cat > "$tmp/leaf.ext" <<'EOF'
basicConstraints=CA:FALSE
keyUsage=critical,digitalSignature,keyAgreement
EOF

topics_xml() {
  local t
  for t in $1; do printf '              <topic>%s</topic>\n' "$t"; done
}

sign() {  # in.xml out.p7s
  openssl smime -sign -text -in "$1" -out "$2" -signer "$out/permissions_ca.pem" -inkey "$out/permissions_ca_key.pem"
}

for id in $identities; do
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/${id}_key.pem" 2>/dev/null
  openssl req -new -key "$out/${id}_key.pem" -subj "/O=$org/CN=$id" -out "$tmp/$id.csr"
  openssl x509 -req -in "$tmp/$id.csr" -CA "$out/identity_ca.pem" -CAkey "$out/identity_ca_key.pem" \
    -CAcreateserial -CAserial "$tmp/identity_ca.srl" -sha256 -days "$days" -extfile "$tmp/leaf.ext" \
    -out "$out/${id}_cert.pem" 2>/dev/null
  subject="$(openssl x509 -in "$out/${id}_cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')"
  cat > "$out/${id}_permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- undertow: what "$id" may publish and subscribe (deploy/security/make_pki.sh) -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${id}_grant">
      <subject_name>${subject}</subject_name>
      <validity>
        <not_before>${now_xml}</not_before>
        <not_after>${end_xml}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>232</max></id_range>
        </domains>
        <publish>
          <topics>
$(topics_xml "${PUB[$id]}")
          </topics>
        </publish>
        <subscribe>
          <topics>
$(topics_xml "${SUB[$id]}")
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$out/${id}_permissions.xml" "$out/${id}_permissions.p7s"
done

# Order of the elements as Fast DDS 2.9's governance parser expects them.
cat > "$out/governance.xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<!-- undertow governance (deploy/security/make_pki.sh): only authenticated participants
     join; discovery, liveliness and every RTPS message encrypted; topics ut/* need
     read and write permission and are encrypted (metadata and data); any other
     topic needs permissions too (none granted). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>232</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>ut/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$out/governance.xml" "$out/governance.p7s"
chmod 600 "$out"/*_key.pem
echo "make_pki.sh: PKI for '$org' in $out (identities: $identities; valid $days days)"
