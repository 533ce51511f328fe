# Prot2Prot render service. Build from the repository root:
#   docker build -f docker/Dockerfile -t prot2prot .
# or `make image` (podman; makes the base images locally where no registry
# is reachable: docker/local-base-images.sh). `make image-test` checks it.

FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY benches benches
# Cargo reads every target the manifest declares, tests included.
COPY tests tests
COPY openapi.yaml ./
# The registry and target folders are build caches (BuildKit / buildah), so
# a rebuild after a source change compiles only the crate. No debug line
# tables in the image's binary: 76 MB -> 10 MB.
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    CARGO_PROFILE_RELEASE_DEBUG=false CARGO_PROFILE_RELEASE_STRIP=symbols \
    cargo build --release --locked --bin prot2prot \
    && cp target/release/prot2prot /usr/local/bin/prot2prot

# From PyPI wheels: the ONNX Runtime shared library and its OpenVINO EP
# plugin, as in development, at the versions requirements-ref.txt pins; and
# ffmpeg for MP4 animations, imageio-ffmpeg's build (libx264, needs only
# glibc; docker/requirements-image.txt pins it): 173 MB, where Debian's
# ffmpeg with its dependencies (mesa, LLVM, X11, ...) is 465 MB.
# The service runs OpenVINO on the CPU only: the GPU and NPU plugins, the GPU
# kernel cache, the Python files and the plugin's duplicate copies under its
# soname (the service loads it by path) stay out: 158 -> 93 MB.
FROM python:3.11-slim-bookworm AS wheels
COPY requirements-ref.txt docker/requirements-image.txt /tmp/
RUN pip install --no-cache-dir --no-deps --target /opt/wheels \
        $(grep -E '^onnxruntime(-ep-openvino)?==' /tmp/requirements-ref.txt) \
        -r /tmp/requirements-image.txt \
    && mkdir -p /opt/lib /opt/bin \
    && mv /opt/wheels/onnxruntime/capi/libonnxruntime.so.1.31.1 /opt/lib/ \
    && mv /opt/wheels/onnxruntime_ep_openvino /opt/lib/ \
    && mv /opt/wheels/imageio_ffmpeg/binaries/ffmpeg-linux-x86_64-* /opt/bin/ffmpeg \
    && /opt/bin/ffmpeg -hide_banner -encoders | grep -q libx264 \
    && cd /opt/lib/onnxruntime_ep_openvino \
    && rm -rf __init__.py __pycache__ cache.json \
        libopenvino_intel_gpu_plugin.so libopenvino_intel_npu_plugin.so \
        libonnxruntime_providers_openvino_plugin.so.1 \
        libonnxruntime_providers_openvino_plugin.so.1.8.1

# Nothing is installed with apt: the CA bundle comes from the build stage
# (for structure downloads over TLS), the rest from the stages above.
FROM debian:bookworm-slim
COPY --from=build /etc/ssl/certs/ca-certificates.crt /etc/ssl/certs/ca-certificates.crt
COPY --from=build /usr/local/bin/prot2prot /usr/local/bin/prot2prot
COPY --from=wheels /opt/bin/ffmpeg /usr/local/bin/ffmpeg
# The plugin finds OpenVINO and TBB beside itself: the folder stays whole.
COPY --from=wheels /opt/lib /usr/local/lib
COPY models /usr/local/share/prot2prot/models
RUN groupadd --system --gid 10001 prot2prot \
    && useradd --system --uid 10001 --gid 10001 --create-home --home-dir /var/lib/prot2prot prot2prot \
    && install -d -o 10001 -g 10001 /var/lib/prot2prot/structures
# Numeric, so that runtimes can check runAsNonRoot without reading /etc/passwd.
USER 10001:10001
ENV PROT2PROT_BIND=0.0.0.0:8080 \
    PROT2PROT_MODELS=/usr/local/share/prot2prot/models \
    PROT2PROT_FETCH_CACHE=/var/lib/prot2prot/structures \
    ORT_DYLIB_PATH=/usr/local/lib/libonnxruntime.so.1.31.1 \
    PROT2PROT_OPENVINO_LIB=/usr/local/lib/onnxruntime_ep_openvino/libonnxruntime_providers_openvino_plugin.so \
    SSL_CERT_FILE=/etc/ssl/certs/ca-certificates.crt
EXPOSE 8080
# No curl in the image: bash's /dev/tcp asks /readyz.
HEALTHCHECK --interval=30s --timeout=3s --start-period=60s \
    CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && head -n1 <&3 | grep -q ' 200 '"]
ENTRYPOINT ["prot2prot"]
CMD ["serve"]
