#!/usr/bin/env bash
# Makes the base images that docker/Dockerfile names in its FROM lines when
# they are neither in local storage nor pullable (no container registry is
# reachable from the development machines). Each stand-in gets the fully
# qualified name a pull would give (docker.io/library/NAME:TAG), so the
# unchanged Dockerfile resolves it locally; with a registry, the real images
# are pulled and nothing is made.
#
#   debian:bookworm-slim       mmdebstrap --variant=minbase of bookworm from this
#                              machine's apt sources, with the official slim
#                              image's dpkg excludes (no man pages, docs, locales)
#   python:3.11-slim-bookworm  that + Debian's python3 (3.11) and pip
#   rust:X-slim-bookworm       that + gcc, libc6-dev and this machine's rustup
#                              toolchain X (the minimal profile: rustc, cargo,
#                              rust-std), laid out as the official image
#                              (RUSTUP_HOME=/usr/local/rustup, CARGO_HOME=/usr/local/cargo).
#                              Debian's rustc cannot stand in: bookworm has 1.63,
#                              trixie 1.85, and the locked `ort` needs 1.92.
#
# Big artefacts go to $PROT2PROT_IMAGE_WORK (default ~/.cache/prot2prot/image),
# images to podman's storage. Needs root, podman and mmdebstrap (`make image`
# installs them from Debian's packages).
set -euo pipefail
cd "$(dirname "$0")/.."
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/docker/containers.conf}
WORK=${PROT2PROT_IMAGE_WORK:-$HOME/.cache/prot2prot/image}
DOCKERFILE=${DOCKERFILE:-docker/Dockerfile}
mkdir -p "$WORK"

log() { echo "local-base-images: $*" >&2; }
die() { log "error: $*"; exit 1; }

qualified() { # debian:bookworm-slim -> docker.io/library/debian:bookworm-slim
    case $1 in
        */*) echo "$1" ;;
        *) echo "docker.io/library/$1" ;;
    esac
}

# This machine's Debian sources (deb822 or one-line), for mmdebstrap and for
# the image's own apt.
apt_sources() {
    local f
    for f in /etc/apt/sources.list.d/debian.sources /etc/apt/sources.list; do
        if [ -s "$f" ] && grep -q bookworm "$f"; then
            echo "$f"
            return
        fi
    done
    die "no bookworm apt sources in /etc/apt (set one in /etc/apt/sources.list.d/debian.sources)"
}

# The CA roots this machine trusts beyond Debian's own (a TLS-inspecting
# proxy's, say), one PEM file each into $1: the stand-ins trust them too, so
# that cargo and pip reach the package registries from inside a build. They
# go to /usr/local/share/ca-certificates, so every ca-certificates install or
# update-ca-certificates in an image built on top keeps them.
host_extra_cas() {
    local dir=$1 bundle=/etc/ssl/certs/ca-certificates.crt known f
    mkdir -p "$dir"
    [ -s "$bundle" ] && command -v openssl >/dev/null || return 0
    known=$(for f in /usr/share/ca-certificates/*/*.crt; do
        [ -f "$f" ] && openssl x509 -noout -fingerprint -sha256 -in "$f"
    done | sort -u)
    awk -v dir="$dir" '/-----BEGIN CERTIFICATE-----/ {n++; out = sprintf("%s/bundle-%03d.pem", dir, n)}
        out {print > out} /-----END CERTIFICATE-----/ {close(out); out = ""}' "$bundle"
    for f in "$dir"/bundle-*.pem; do
        [ -e "$f" ] || continue
        if grep -qxF "$(openssl x509 -noout -fingerprint -sha256 -in "$f")" <<<"$known"; then
            rm -f "$f"
        else
            mv "$f" "${f%.pem}.crt"
            log "the stand-ins trust this machine's extra CA $(openssl x509 -noout -subject -in "${f%.pem}.crt")"
        fi
    done
}

make_debian() {
    local name=$1 tar=$WORK/bookworm-minbase.tar
    command -v mmdebstrap >/dev/null || die "mmdebstrap is missing (apt-get install mmdebstrap)"
    local sources include=()
    sources=$(apt_sources)
    # Like the official image, no ca-certificates, unless apt needs them.
    grep -q 'https://' "$sources" && include=(--include=ca-certificates)
    local cas=$WORK/extra-cas
    rm -rf "$cas"
    host_extra_cas "$cas"
    log "building $name with mmdebstrap (minbase) into $tar"
    # As lean as the official slim image: its dpkg excludes (for every package
    # installed on top too), and merged /usr through the usr-is-merged hook
    # rather than usrmerge (which brings perl, 47 MB).
    mmdebstrap --variant=minbase "${include[@]}" --quiet \
        --hook-dir=/usr/share/mmdebstrap/hooks/merged-usr \
        --dpkgopt='path-exclude=/usr/share/man/*' \
        --dpkgopt='path-exclude=/usr/share/doc/*' \
        --dpkgopt='path-include=/usr/share/doc/*/copyright' \
        --dpkgopt='path-exclude=/usr/share/info/*' \
        --dpkgopt='path-exclude=/usr/share/locale/*' \
        --dpkgopt='path-exclude=/usr/share/groff/*' \
        --dpkgopt='path-exclude=/usr/share/lintian/*' \
        --aptopt='APT::Install-Recommends "false"' \
        --customize-hook="mkdir -p \"\$1/usr/local/share/ca-certificates\" && cp -r '$cas/.' \"\$1/usr/local/share/ca-certificates/\"" \
        bookworm "$tar" "$sources"
    podman import --quiet --change 'CMD ["bash"]' "$tar" "$name" >/dev/null
    rm -rf "$tar" "$cas"
}

make_python() {
    local name=$1 debian
    debian=$(qualified debian:bookworm-slim)
    log "building $name from $debian + Debian's python3"
    # pip installs as in the official image: no PEP 668 marker, `python` and
    # `pip` on the PATH.
    podman build --quiet --pull=never -t "$name" -f - "$WORK" >/dev/null <<EOF
FROM $debian
RUN apt-get update \\
    && apt-get install -y --no-install-recommends python3 python3-pip \\
    && rm -rf /var/lib/apt/lists/* /usr/lib/python3.11/EXTERNALLY-MANAGED \\
    && ln -s /usr/bin/python3 /usr/local/bin/python \\
    && { command -v pip >/dev/null || ln -s /usr/bin/pip3 /usr/local/bin/pip; } \\
    && python --version | grep -q '^Python 3\.11\.'
CMD ["python3"]
EOF
}

make_rust() {
    local name=$1 want=$2 sysroot version triple ctx debian
    debian=$(qualified debian:bookworm-slim)
    command -v rustc >/dev/null || die "no rustc on this machine to put into $name"
    version=$(rustc --version | awk '{print $2}')
    case $version in
        "$want" | "$want".*) ;;
        *) die "$name needs Rust $want, this machine's rustc is $version: change the FROM line or install that toolchain" ;;
    esac
    sysroot=$(rustc --print sysroot)
    triple=$(rustc -vV | awk '/^host:/ {print $2}')
    command -v rustup >/dev/null || die "rustup is missing (the stand-in lays the toolchain out as rustup does)"
    log "building $name from $debian + the toolchain in $sysroot ($version)"
    ctx=$WORK/rust-context
    rm -rf "$ctx"
    mkdir -p "$ctx/rustup/toolchains/$version-$triple/bin" "$ctx/cargo/bin"
    # Hard links where possible: the toolchain is about 520 MB.
    cp -al "$sysroot/lib" "$ctx/rustup/toolchains/$version-$triple/" 2>/dev/null \
        || cp -a "$sysroot/lib" "$ctx/rustup/toolchains/$version-$triple/"
    cp -a "$sysroot"/bin/{cargo,rustc,rustdoc} "$ctx/rustup/toolchains/$version-$triple/bin/"
    printf 'version = "12"\ndefault_toolchain = "%s"\nprofile = "minimal"\nauto_self_update = "disable"\n' \
        "$version-$triple" >"$ctx/rustup/settings.toml"
    cp "$(command -v rustup)" "$ctx/cargo/bin/rustup"
    for p in cargo rustc rustdoc; do ln -s rustup "$ctx/cargo/bin/$p"; done
    podman build --quiet --pull=never -t "$name" -f - "$ctx" >/dev/null <<EOF
FROM $debian
ENV RUSTUP_HOME=/usr/local/rustup \\
    CARGO_HOME=/usr/local/cargo \\
    PATH=/usr/local/cargo/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \\
    RUST_VERSION=$version
RUN apt-get update \\
    && apt-get install -y --no-install-recommends ca-certificates gcc libc6-dev \\
    && rm -rf /var/lib/apt/lists/*
COPY rustup /usr/local/rustup
COPY cargo /usr/local/cargo
RUN rustc --version && cargo --version
EOF
    rm -rf "$ctx"
}

# The FROM images, the Debian base first (the others are made from it).
mapfile -t bases < <(awk 'toupper($1) == "FROM" {print $2}' "$DOCKERFILE" | sort -u)
[ ${#bases[@]} -gt 0 ] || die "$DOCKERFILE has no FROM lines"
for base in debian:bookworm-slim "${bases[@]}"; do
    name=$(qualified "$base")
    if podman image exists "$name"; then
        continue
    fi
    if timeout 120 podman pull --quiet "$name" >/dev/null 2>&1; then
        log "pulled $name"
        continue
    fi
    case $base in
        debian:bookworm-slim) make_debian "$name" ;;
        python:3.11-slim-bookworm) make_python "$name" ;;
        rust:*-slim-bookworm)
            v=${base#rust:}
            make_rust "$name" "${v%-slim-bookworm}"
            ;;
        *) die "cannot pull $name and have no recipe to make it locally" ;;
    esac
    log "made $name locally"
done
