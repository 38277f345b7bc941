#!/usr/bin/env bash
# Fixture of the security tests: two unrelated test PKIs and a few bad files.
#   make_test_pki.sh SOURCE_DIR OUT
# OUT/pki     deploy/security/make_pki.sh (org undertow)
# OUT/rogue   the same tool again, org "intruders": another identity CA and
#             permissions CA, self-consistent, plus "intruder" (may publish and
#             subscribe ut/* as far as its own CA is concerned)
# OUT/bad/    planner_expired_cert.pem (signed by OUT/pki's identity CA, valid
#             2020-01-01..2020-01-02), planner_future_cert.pem (valid from 2040),
#             governance_lax.p7s (OUT/pki's governance with write access control
#             off, signed by OUT/pki's permissions CA: a peer whose own checks
#             let it write anything; the remote side must still refuse it)
set -euo pipefail
src="$1"
out="$2"
rm -rf "$out"
mkdir -p "$out/bad"
bash "$src/deploy/security/make_pki.sh" "$out/pki" >/dev/null
bash "$src/deploy/security/make_pki.sh" --org intruders "$out/rogue" >/dev/null

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat > "$work/ca.cnf" <<EOF
[ ca ]
default_ca = test_ca
[ test_ca ]
database = $work/index.txt
new_certs_dir = $work
serial = $work/serial
default_md = sha256
policy = any
unique_subject = no
[ any ]
organizationName = supplied
commonName = supplied
EOF
: > "$work/index.txt"
echo 01 > "$work/serial"
openssl req -new -key "$out/pki/planner_key.pem" -subj "/O=undertow/CN=planner" -out "$work/planner.csr"
issue() {  # out start end
  openssl ca -batch -notext -preserveDN -config "$work/ca.cnf" -cert "$out/pki/identity_ca.pem" \
    -keyfile "$out/pki/identity_ca_key.pem" -in "$work/planner.csr" -out "$1" -startdate "$2" -enddate "$3" \
    2>"$work/ca.log" || { cat "$work/ca.log" >&2; exit 1; }
}
issue "$out/bad/planner_expired_cert.pem" 20200101000000Z 20200102000000Z
issue "$out/bad/planner_future_cert.pem" 20400101000000Z 20410101000000Z

# The other CA's "intruder": may publish and subscribe every ut/* topic (by its own CA).
r="$out/rogue"
openssl ecparam -name prime256v1 -genkey -noout -out "$r/intruder_key.pem" 2>/dev/null
openssl req -new -key "$r/intruder_key.pem" -subj "/O=intruders/CN=intruder" -out "$work/intruder.csr"
openssl x509 -req -in "$work/intruder.csr" -CA "$r/identity_ca.pem" -CAkey "$r/identity_ca_key.pem" \
  -CAcreateserial -CAserial "$work/rogue.srl" -sha256 -days 30 -out "$r/intruder_cert.pem" 2>/dev/null
sed -e 's#<subject_name>[^<]*</subject_name>#<subject_name>CN=intruder,O=intruders</subject_name>#' \
    -e 's#<topic>ut/heartbeat</topic>#<topic>ut/*</topic>#' "$r/monitor_permissions.xml" > "$r/intruder_permissions.xml"
openssl smime -sign -text -in "$r/intruder_permissions.xml" -out "$r/intruder_permissions.p7s" \
  -signer "$r/permissions_ca.pem" -inkey "$r/permissions_ca_key.pem"

sed 's#<enable_write_access_control>true</enable_write_access_control>#<enable_write_access_control>false</enable_write_access_control>#' \
  "$out/pki/governance.xml" > "$out/bad/governance_lax.xml"
openssl smime -sign -text -in "$out/bad/governance_lax.xml" -out "$out/bad/governance_lax.p7s" \
  -signer "$out/pki/permissions_ca.pem" -inkey "$out/pki/permissions_ca_key.pem"
echo "test PKIs in $out"
