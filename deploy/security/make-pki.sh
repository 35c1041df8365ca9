#!/usr/bin/env bash
# The fleet's DDS Security material (issue 9, docs/security.md), made with OpenSSL:
#
#   make-pki.sh init DIR                      identity CA, permissions CA, signed governance, CRL
#   make-pki.sh issue DIR NAME ROLE [options] an identity: key, certificate, signed permissions
#   make-pki.sh revoke DIR NAME               puts NAME's certificate on the CRL (DIR/crl.pem)
#   make-pki.sh dev-fleet DIR                 init + the identities of deploy/fleets/*.pbtxt
#
# ROLE and what its signed permissions grant (every other publish or subscribe is denied; the
# DDS partition "mmsi.<MMSI>" carries the data of, or for, that ship):
#   leader   --mmsi M            publish position_report, static_voyage_data in mmsi.M
#   vessel   --mmsi M            publish own_ship_state, static_voyage_data in mmsi.M;
#                                subscribe thrust_command in mmsi.M
#   follower --mmsi M --leader-mmsi L (both repeatable: a follower of several pairs)
#                                publish thrust_command, coordination_status in mmsi.M;
#                                subscribe position_report, static_voyage_data, own_ship_state
#                                (a convoy leader) in mmsi.L and
#                                own_ship_state, station_setpoint, coordination_status,
#                                static_voyage_data in mmsi.M
#   operator                     subscribe every topic; publish station_setpoint in mmsi.*
#   observer, recorder           subscribe every topic
#   traffic, ais                 publish position_report, static_voyage_data in the partition
#                                named as the role (never in mmsi.*: they cannot pose as a ship
#                                of the fleet); ais also subscribes position_report,
#                                static_voyage_data and own_ship_state (its AIVDM outputs)
# issue options: --days N (validity from now, default 365), --start/--end YYYYMMDDHHMMSSZ
# (explicit validity of certificate and permissions), --domain D (default 0-232: any).
#
# Layout of DIR: identity_ca.pem, permissions_ca.pem, governance.p7s (+ .xml), crl.pem, and
# identities/<NAME>/{cert.pem,key.pem,permissions.p7s,permissions.xml,role}; the CA keys stay
# in DIR/ca/ (keep that directory off the ships in a real fleet). Keys are EC P-256.
set -euo pipefail

die() { echo "make-pki.sh: $*" >&2; exit 1; }
usage() { sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-0}"; }

[[ $# -ge 1 ]] || usage 1
cmd=$1; shift
[[ $cmd == -h || $cmd == --help ]] && usage 0
[[ $# -ge 1 ]] || die "$cmd: missing DIR"
dir=$1; shift
ca="$dir/ca"

ossl() { openssl "$@" 2>"$dir/.openssl.err" || { cat "$dir/.openssl.err" >&2; die "openssl $1 failed"; }; }

ca_conf() {  # $1: which CA (identity|permissions)
  cat <<CONF
[ ca ]
default_ca = this_ca
[ this_ca ]
dir = $ca/$1
database = \$dir/index.txt
serial = \$dir/serial
crlnumber = \$dir/crlnumber
new_certs_dir = \$dir/issued
certificate = $ca/$1_ca.pem
private_key = $ca/$1_ca.key
default_md = sha256
default_days = 365
default_crl_days = 3650
policy = any_policy
unique_subject = no
copy_extensions = none
[ any_policy ]
commonName = supplied
organizationName = optional
organizationalUnitName = optional
[ leaf ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
CONF
}

make_ca() {  # $1: identity|permissions
  mkdir -p "$ca/$1/issued"
  : > "$ca/$1/index.txt"
  echo 1000 > "$ca/$1/serial"
  echo 1000 > "$ca/$1/crlnumber"
  ca_conf "$1" > "$ca/$1/openssl.cnf"
  ossl ecparam -name prime256v1 -genkey -noout -out "$ca/$1_ca.key"
  chmod 600 "$ca/$1_ca.key"
  ossl req -new -x509 -sha256 -days 3650 -key "$ca/$1_ca.key" -out "$ca/$1_ca.pem" \
    -subj "/O=Alongside/OU=$1 CA/CN=Alongside $1 CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
  cp "$ca/$1_ca.pem" "$dir/$1_ca.pem"
}

governance_xml() {
  cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- Alongside governance (issue 9, docs/security.md): no unauthenticated participant may join;
     discovery and liveliness are encrypted; commands and setpoints are encrypted, every other
     topic signed; every topic is access-controlled for reading and writing. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
$(for t in alongside/thrust_command alongside/station_setpoint; do topic_rule "$t" ENCRYPT ENCRYPT; done)
$(topic_rule 'alongside/*' SIGN NONE)
$(topic_rule '*' SIGN NONE)
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
}

topic_rule() {  # topic metadata data
  cat <<XML
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
XML
}

sign_smime() {  # in.xml out.p7s
  ossl smime -sign -in "$1" -text -out "$2" -signer "$ca/permissions_ca.pem" \
    -inkey "$ca/permissions_ca.key" -outform SMIME
}

gencrl() {
  ossl ca -config "$ca/identity/openssl.cnf" -gencrl -out "$dir/crl.pem" -batch
}

rule() {  # publish|subscribe partition topic...
  local kind=$1 part=$2; shift 2
  echo "        <$kind>"
  echo "          <topics>"
  for t in "$@"; do echo "            <topic>alongside/$t</topic>"; done
  echo "          </topics>"
  echo "          <partitions><partition>$part</partition></partitions>"
  echo "        </$kind>"
}

grants() {  # role mmsi leader_mmsi
  case $1 in
    leader) rule publish "mmsi.$2" position_report static_voyage_data ;;
    vessel)
      rule publish "mmsi.$2" own_ship_state static_voyage_data
      rule subscribe "mmsi.$2" thrust_command ;;
    follower)
      # $2 / $3: space-separated lists (a follower of several pairs, issue 10). A leader's
      # own_ship_state too: a convoy pair is led by another vessel's OwnShipState.
      local m
      for m in $2; do
        rule publish "mmsi.$m" thrust_command coordination_status
        rule subscribe "mmsi.$m" own_ship_state station_setpoint coordination_status \
          static_voyage_data
      done
      for m in $3; do rule subscribe "mmsi.$m" position_report static_voyage_data own_ship_state; done ;;
    operator)
      rule publish "mmsi.*" station_setpoint
      rule subscribe "*" '*' ;;
    observer|recorder) rule subscribe "*" '*' ;;
    traffic) rule publish traffic position_report static_voyage_data ;;
    ais)
      rule publish ais position_report static_voyage_data
      rule subscribe "*" position_report static_voyage_data own_ship_state ;;
  esac
}

cmd_init() {
  [[ -e "$dir/identity_ca.pem" ]] && die "init: $dir already holds a PKI (identity_ca.pem)"
  mkdir -p "$dir/identities"
  make_ca identity
  make_ca permissions
  governance_xml > "$dir/governance.xml"
  sign_smime "$dir/governance.xml" "$dir/governance.p7s"
  gencrl
  echo "make-pki.sh: PKI in $dir (identity CA, permissions CA, governance.p7s, crl.pem)"
}

cmd_issue() {
  [[ $# -ge 2 ]] || die "issue: usage: issue DIR NAME ROLE [--mmsi M] [--leader-mmsi L] [--days N] [--start T --end T] [--domain D]"
  local name=$1 role=$2; shift 2
  local mmsi="" leader="" days=365 start="" end="" domain=""
  while [[ $# -gt 0 ]]; do
    case $1 in
      --mmsi) mmsi=${mmsi:+$mmsi }$2; shift 2 ;;
      --leader-mmsi) leader=${leader:+$leader }$2; shift 2 ;;
      --days) days=$2; shift 2 ;;
      --start) start=$2; shift 2 ;;
      --end) end=$2; shift 2 ;;
      --domain) domain=$2; shift 2 ;;
      *) die "issue: unknown option '$1'" ;;
    esac
  done
  [[ -f "$ca/identity_ca.key" ]] || die "issue: $dir has no CA (run: make-pki.sh init $dir)"
  [[ $name =~ ^[a-z][a-z0-9_-]*$ ]] || die "issue: identity name '$name' must match [a-z][a-z0-9_-]*"
  case $role in
    leader|vessel) [[ $mmsi =~ ^[0-9]{9}$ ]] || die "issue: role $role needs one --mmsi (9 digits), got '$mmsi'" ;;
    follower)
      # Repeatable: a follower of several pairs (alongside-follower --pairs) needs every vessel
      # and every leader of its pairs.
      [[ $mmsi =~ ^[0-9]{9}( [0-9]{9})*$ ]] || die "issue: role follower needs --mmsi of its vessel (9 digits; repeat it for each vessel of a multi-pair follower), got '$mmsi'"
      [[ $leader =~ ^[0-9]{9}( [0-9]{9})*$ ]] || die "issue: role follower needs --leader-mmsi (9 digits; repeatable), got '$leader'" ;;
    operator|observer|recorder|traffic|ais) ;;
    *) die "issue: unknown role '$role' (leader, vessel, follower, operator, observer, recorder, traffic, ais)" ;;
  esac
  local out="$dir/identities/$name"
  [[ -e "$out/cert.pem" ]] && die "issue: identity '$name' exists in $dir (revoke it, then remove $out)"
  mkdir -p "$out"
  local subject="/O=Alongside/OU=$role/CN=$name"
  ossl ecparam -name prime256v1 -genkey -noout -out "$out/key.pem"
  chmod 600 "$out/key.pem"
  ossl req -new -key "$out/key.pem" -subj "$subject" -out "$out/req.pem"
  local validity=(-days "$days")
  if [[ -n $start || -n $end ]]; then
    [[ -n $start && -n $end ]] || die "issue: --start and --end go together"
    validity=(-startdate "$start" -enddate "$end")
  fi
  ossl ca -config "$ca/identity/openssl.cnf" -batch -notext -extensions leaf "${validity[@]}" \
    -in "$out/req.pem" -out "$out/cert.pem"
  rm -f "$out/req.pem"
  # The permissions' subject_name as OpenSSL prints it (RFC 2253 order), which Fast DDS compares.
  local dn not_before not_after
  dn=$(openssl x509 -in "$out/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  not_before=$(date -u -d "$(openssl x509 -in "$out/cert.pem" -noout -startdate | cut -d= -f2)" +%Y-%m-%dT%H:%M:%S)
  not_after=$(date -u -d "$(openssl x509 -in "$out/cert.pem" -noout -enddate | cut -d= -f2)" +%Y-%m-%dT%H:%M:%S)
  local domains="<id_range><min>0</min><max>232</max></id_range>"
  [[ -n $domain ]] && domains="<id>$domain</id>"
  cat > "$out/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- Alongside permissions of identity '$name', role $role${mmsi:+, MMSI $mmsi}${leader:+, leader $leader} (make-pki.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <permissions>
    <grant name="$name">
      <subject_name>$dn</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        <domains>$domains</domains>
$(grants "$role" "$mmsi" "$leader")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign_smime "$out/permissions.xml" "$out/permissions.p7s"
  printf '%s\n' "$role" > "$out/role"
  echo "make-pki.sh: identity '$name' ($role${mmsi:+ $mmsi}) in $out, valid $not_before .. $not_after UTC"
}

cmd_revoke() {
  [[ $# -eq 1 ]] || die "revoke: usage: revoke DIR NAME"
  local cert="$dir/identities/$1/cert.pem"
  [[ -f $cert ]] || die "revoke: no certificate $cert"
  ossl ca -config "$ca/identity/openssl.cnf" -revoke "$cert" -batch
  gencrl
  echo "make-pki.sh: '$1' revoked; $dir/crl.pem updated (restart the fleet's processes to load it)"
}

cmd_dev_fleet() {
  cmd_init
  cmd_issue leader leader --mmsi 257000001
  cmd_issue vessel vessel --mmsi 257000002
  cmd_issue follower follower --mmsi 257000002 --leader-mmsi 257000001
  cmd_issue monitor operator
  cmd_issue observer observer
  cmd_issue recorder recorder
  cmd_issue traffic traffic
  cmd_issue ais ais
}

command -v openssl >/dev/null || die "openssl not found (apt-get install openssl)"
mkdir -p "$dir"
case $cmd in
  init) [[ $# -eq 0 ]] || die "init: unexpected '$1'"; cmd_init ;;
  issue) cmd_issue "$@" ;;
  revoke) cmd_revoke "$@" ;;
  dev-fleet) [[ $# -eq 0 ]] || die "dev-fleet: unexpected '$1'"; cmd_dev_fleet ;;
  *) die "unknown command '$cmd' (init, issue, revoke, dev-fleet)" ;;
esac
rm -f "$dir/.openssl.err"
