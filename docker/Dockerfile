# Prot2Prot render service. Build from the repository root:
#   docker build -f docker/Dockerfile -t prot2prot .
# (No Docker engine runs on the development machines; this file is unbuilt
# there — see README.)

FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY benches benches
COPY openapi.yaml ./
RUN cargo build --release --locked --bin prot2prot

# The ONNX Runtime shared library and its OpenVINO EP plugin come from the
# PyPI wheels, as in development, at the versions requirements-ref.txt pins.
FROM python:3.11-slim-bookworm AS ort
COPY requirements-ref.txt /tmp/
RUN pip install --no-cache-dir --no-deps \
    $(grep -E '^onnxruntime(-ep-openvino)?==' /tmp/requirements-ref.txt)

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates curl ffmpeg \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/prot2prot /usr/local/bin/prot2prot
COPY --from=ort /usr/local/lib/python3.11/site-packages/onnxruntime/capi/libonnxruntime.so.1.31.1 /usr/local/lib/
# The plugin finds OpenVINO and TBB beside itself: the folder stays whole.
COPY --from=ort /usr/local/lib/python3.11/site-packages/onnxruntime_ep_openvino /usr/local/lib/onnxruntime_ep_openvino
COPY models /usr/local/share/prot2prot/models
RUN useradd --system --uid 10001 --create-home --home-dir /var/lib/prot2prot prot2prot
USER prot2prot
ENV PROT2PROT_BIND=0.0.0.0:8080 \
    PROT2PROT_MODELS=/usr/local/share/prot2prot/models \
    PROT2PROT_FETCH_CACHE=/var/lib/prot2prot/structures \
    ORT_DYLIB_PATH=/usr/local/lib/libonnxruntime.so.1.31.1 \
    PROT2PROT_OPENVINO_LIB=/usr/local/lib/onnxruntime_ep_openvino/libonnxruntime_providers_openvino_plugin.so
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=20s \
    CMD curl -fsS http://127.0.0.1:8080/readyz || exit 1
ENTRYPOINT ["prot2prot"]
CMD ["serve"]
