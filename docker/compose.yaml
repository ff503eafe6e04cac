# The demo: camnavd on the bundled demo building, its three cameras served over RTSP by a second
# container from the rendered footage. From the repository root:
#   docker compose -f docker/compose.yaml up --build
# then open http://localhost:8080/ (the first build renders the footage: a few minutes).
# camnavd shares the cameras container's network, so the building file's
# rtsp://127.0.0.1:8554/CAMERA_ID addresses reach the RTSP server unchanged.
# A real building: docker/compose.building.yaml.
name: camnav-demo
services:
  demo-cameras:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: demo-cameras
    ports:
      - "8080:8080"   # camnavd's, published here because camnavd uses this network
    restart: unless-stopped
  camnavd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: demo
    network_mode: "service:demo-cameras"
    depends_on:
      - demo-cameras
    volumes:
      - camnav-data:/data
    restart: unless-stopped
volumes:
  camnav-data:
