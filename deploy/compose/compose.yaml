# Three motiondbd replicas on one PostgreSQL database behind nginx (gRPC load balancing), as a
# single-host example of the scaled-out setup (README "PostgreSQL and replicas").
#
#   docker build -f deploy/Dockerfile -t motiondb .        (the image needs libpq5 at run time)
#   docker compose -f deploy/compose/compose.yaml up -d
#   motiondb --server 127.0.0.1:50051 stats
#
# Replicas are stateless: scale with more "motiondbd-N" services (and server lines in
# nginx.conf). Only PostgreSQL keeps data (the pgdata volume). The password here is an example:
# use a secret (POSTGRES_PASSWORD_FILE, PGPASSFILE) in a real deployment.
name: motiondb

x-replica: &replica
  image: motiondb
  restart: unless-stopped
  depends_on:
    postgres:
      condition: service_healthy
  environment:
    # Overrides "db" of the image's config file; the URI selects the PostgreSQL backend.
    MOTIONDB_DB: postgresql://motiondb@postgres:5432/motiondb
    PGPASSWORD: change-me
  expose: ["50051"]

services:
  postgres:
    image: postgres:15-bookworm
    restart: unless-stopped
    environment:
      POSTGRES_USER: motiondb
      POSTGRES_PASSWORD: change-me
      POSTGRES_DB: motiondb
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "motiondb", "-d", "motiondb"]
      interval: 2s
      retries: 30

  motiondbd-1: *replica
  motiondbd-2: *replica
  motiondbd-3: *replica

  nginx:
    image: nginx:1.22
    restart: unless-stopped
    depends_on: [motiondbd-1, motiondbd-2, motiondbd-3]
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    ports:
      - "127.0.0.1:50051:50051"

volumes:
  pgdata:
