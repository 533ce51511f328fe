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
    volumes:
      - structures:/var/lib/prot2prot
    stop_grace_period: 60s
    restart: unless-stopped
volumes:
  structures: {}
