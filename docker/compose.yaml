# docker compose -f docker/compose.yaml up --build
services:
  prot2prot:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    environment:
      PROT2PROT_LOG_FORMAT: json
      PROT2PROT_QUEUE: "16"
      PROT2PROT_CACHE_BYTES: "268435456"
      # PROT2PROT_OFFLINE: "true"   # serve only cached structures
    # As deploy/k8s runs it: only /tmp (MP4 encoding) and the structure
    # cache are writable.
    read_only: true
    tmpfs:
      - /tmp
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    volumes:
      - structures:/var/lib/prot2prot/structures
    stop_grace_period: 60s
    restart: unless-stopped
volumes:
  structures: {}
