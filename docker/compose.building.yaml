# camnavd for a real building, next to its video system. Put in ./config (beside this file):
#   building.json   the building file; camera sources with credentials written as placeholders,
#                   e.g. "rtsp://{CAM_LOBBY_USER}:{CAM_LOBBY_PASSWORD}@10.0.0.21/stream1"
#   admin-token     one line, 16+ characters (the admin page's and admin API's bearer token)
#   tls.crt tls.key the HTTPS certificate and key (phones need HTTPS for the camera)
# and give the cameras' credentials in the environment (or an .env file beside this file):
#   CAM_LOBBY_USER=... CAM_LOBBY_PASSWORD=... docker compose -f docker/compose.building.yaml up -d
# The placeholders are read when the building loads and never appear in logs or answers.
name: camnav
services:
  camnavd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: camnavd
    command: ["--building", "/config/building.json", "--data", "/data",
              "--listen", "0.0.0.0:8443", "--web-root", "/usr/share/camnav/web",
              "--vocabulary", "/usr/share/camnav/vocabulary/brisk-k10-l4.voc",
              "--admin-token-file", "/config/admin-token",
              "--tls-cert", "/config/tls.crt", "--tls-key", "/config/tls.key"]
    environment:
      CAM_LOBBY_USER: ${CAM_LOBBY_USER:?the lobby camera's RTSP user}
      CAM_LOBBY_PASSWORD: ${CAM_LOBBY_PASSWORD:?the lobby camera's RTSP password}
    ports:
      - "8443:8443"
    volumes:
      - ./config:/config:ro
      - camnav-data:/data
    healthcheck:
      test: ["CMD", "camnavd", "--healthcheck", "--listen", "127.0.0.1:8443",
             "--tls-cert", "/config/tls.crt", "--tls-key", "/config/tls.key"]
      interval: 15s
      timeout: 5s
      start_period: 20s
    restart: unless-stopped
volumes:
  camnav-data:
