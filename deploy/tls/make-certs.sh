#!/bin/sh
# A private CA and the certificates of deploy/zenoh/*.json5 (EC P-256, openssl), into DIR:
#   deploy/tls/make-certs.sh DIR <companion-ip>
# ca.pem/ca.key (keep ca.key offline), mavp-onboard.{pem,key} (server, SAN = the companion's address),
# mavp-ground.{pem,key} (client, CN checked by the companion's access control), mavp-viewer.{pem,key}.
# Copy to /etc/mavp/tls/ on each machine only what it needs: companion: ca.pem mavp-onboard.*;
# ground PC: ca.pem mavp-ground.*. Keys are mode 600, owned by the mavp user.
set -eu
dir="${1:?usage: make-certs.sh DIR COMPANION_IP}"
ip="${2:?usage: make-certs.sh DIR COMPANION_IP}"
days="${DAYS:-365}"
mkdir -p "$dir"
cd "$dir"
umask 077
[ -e ca.key ] || openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days "$days" \
    -subj "/CN=mavp-lab-ca" -keyout ca.key -out ca.pem
cert() {  # name subjectAltName
    openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=$1" \
        -keyout "$1.key" -out "$1.csr"
    printf 'subjectAltName=%s\nextendedKeyUsage=serverAuth,clientAuth\n' "$2" > "$1.ext"
    openssl x509 -req -in "$1.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -days "$days" \
        -extfile "$1.ext" -out "$1.pem"
    rm -f "$1.csr" "$1.ext"
}
cert mavp-onboard "IP:$ip"
cert mavp-ground "DNS:mavp-ground"
cert mavp-viewer "DNS:mavp-viewer"
chmod 600 ./*.key
chmod 644 ./*.pem
echo "certificates in $dir"
