# robomech puspu sweep --config examples/sweep_designs.yaml --out runs/designs [--resume] [--scheduler tcp://HOST:8786]
kind: puspu.design
grid:
  platform_radius: {start: 0.04, stop: 0.15, num: 4}
  link_length: [0.35 m, 0.4 m, 0.45 m, 0.5 m]
  platform_angle: [15 deg, 30 deg, 45 deg]
fixed: {base_radius: 0.5 m, z: 0.3 m, gci_samples: 2000}
seed: 0
chunk_size: 12
