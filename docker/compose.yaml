# fosusp lab stack. Profiles: `sim` (the simulated bench, anywhere) and `hw` (the lab bench:
# INSTRON 8800 + NI cDAQ-9188). From the repository root:
#   docker compose -f docker/compose.yaml --profile sim up --build
#   docker compose -f docker/compose.yaml --profile hw run --rm preflight
#   docker compose -f docker/compose.yaml --profile hw up bench
# Not run on the development machine (no Docker engine there); see docker/README.md.
name: fosusp

x-ros: &ros
  # One container runs the whole graph (launcher + four node processes); Fast DDS uses shared
  # memory between them, and Docker's default 64 MB /dev/shm is too small for 1 kHz streams.
  shm_size: "1gb"
  environment:
    ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    ROS_DOMAIN_ID: "42"
  volumes:
    - ../out:/opt/fosusp/out        # bags, node logs and reports (out/runs/bags/<run id>/, out/runs/.logs/<UTC time>-<pid>/, out/campaigns/<name>/)

services:
  sim:
    <<: *ros
    profiles: [sim]
    image: fosusp:kilted
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: fosusp
    command: ["python3", "-m", "fosusp_bringup", "up", "--sim", "--config", "config/bench_sim.yaml"]

  preflight:
    <<: *ros
    profiles: [hw]
    image: fosusp:kilted-hw
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: hw
    network_mode: host              # the cDAQ-9188 is an Ethernet chassis on the lab network
    privileged: true                # NI-DAQmx talks to its kernel modules (installed on the host)
    volumes:
      - ../out:/opt/fosusp/out
      - ../config/bench_cdaq9188.yaml:/opt/fosusp/config/bench_cdaq9188.yaml:ro
    command: ["python3", "-m", "bench_nodes.backends.nidaqmx_preflight", "config/bench_cdaq9188.yaml"]

  bench:
    <<: *ros
    profiles: [hw]
    image: fosusp:kilted-hw
    network_mode: host
    privileged: true
    volumes:
      - ../out:/opt/fosusp/out
      - ../config/bench_cdaq9188.yaml:/opt/fosusp/config/bench_cdaq9188.yaml:ro
    depends_on:
      preflight:
        condition: service_completed_successfully
    command: ["python3", "-m", "fosusp_bringup", "up", "--hw", "--bench", "config/bench_cdaq9188.yaml"]
