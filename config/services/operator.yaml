# undertow (the operator CLI, services/operator): the DDS settings, read as a
# service reads its own (service.hpp): env UNDERTOW_DDS_DOMAIN and --domain
# override the domain; UNDERTOW_DDS_PARTICIPANT_FILE/_PROFILE the participant
# (a tether host: its tether profile); UNDERTOW_DDS_SECURITY_DIR turns
# DDS-Security on with the identity "operator" (deploy/security/make_pki.sh).
log_level: warn
dds:
  domain_id: 42                       # deploy/local.yaml's, vehicle.yaml's and topside.yaml's
  qos_file: ../dds/undertow_qos.xml   # relative to this file
  participant_profile: ""             # "" = localhost-only participant
  heartbeat_period_ms: 200
  # UDP on 127.0.0.1 only: setting up the shared-memory transport costs a fresh
  # CLI 50-150 ms before its first packet (measured), an e-stop's budget is 250.
  shared_memory: false
