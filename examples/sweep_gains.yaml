# robomech control sweep --config examples/sweep_gains.yaml --out runs/gains [--resume] [--scheduler tcp://HOST:8786]
kind: control.simulate
grid:
  controller: [pid, computed-torque, improved-mrac]
  payload: [0 kg, 5 kg, 10 kg, 15 kg]
  kp: {start: 50.0, stop: 400.0, num: 4}
fixed: {arm: thesis-2dof, t_end: 2 s, kd: 20.0}
seed: 0
chunk_size: 16
