# Primary config of `flexilc run`. Every parameter and path lives in conf/ or experiments/.
defaults:
  - base_config        # dataclass schema (flexilc/config/schema.py): typos and wrong types fail early
  - _self_
  - plant: two_link_paper
  - feedback: pd_link
  - learner: third_order
  - scenario: nominal
  - reference: paper
  - experiment: null   # named presets in experiments/, e.g. experiment=sec6_1_nominal_pd_q_first
  - override hydra/sweeper: flexilc  # Hydra's basic sweeper, checking big sweeps quickly (hydra_plugins/flexilc_sweeper)
  - override hydra/job_logging: stdout  # log records to the terminal only: no (empty) flexilc.log in every run folder

trials: 30             # number of learning trials (≥ 1); the first runs with v = 0
seed: 0                # seed of the measurement noise

sim:
  dt: 0.001            # RK4 step and sampling period, s
  T: 3.0               # trial horizon, s
  q_bound: 20.0        # |q_i| beyond this (rad) counts as divergence
  memory_budget_gb: null  # refuse a run or analysis estimated above this (GiB); null = half the machine

measured:              # how `flexilc learn-step` reads a measured trial of a real arm
  derive:              # dq, ddq missing from the log: zero-phase Butterworth low-pass of q, then central differences
    cutoff_hz: 20.0    # Hz, one pass
    order: 2
  resample: false      # true: a constant-rate log at another period is interpolated onto sim.dt
  jitter: 0.1          # a time stamp may lie this fraction of sim.dt off its grid time (beyond: a gap or uneven step)
  v_tol: 1.0e-6        # the log's v must equal the input learn-step issued, to this fraction of its peak (≥ 1 N·m)
  joints: null         # the config's joints by name, in its order (ROS 2 bags); null: joint1 … jointn, a URDF's own names
  topics:              # ROS 2 bags (flexilc/io/rosbag.py), both sensor_msgs/msg/JointState
    states: /joint_states  # q = position, dq = velocity, u = effort (where present)
    input: /flexilc/v      # the learning input applied, v = effort

identify:              # `flexilc identify` (flexilc/apps/identify.py): the plant's parameters from measured trials
  params: [K, J, F1, Fm]  # every joint's; or K2, F1_2 (joint 2); m, m2: masses (the two-link arm, a planar chain)
  signals: {q: 1.0e-3}    # fitted signals (q, dq, ddq, u; measured ones only) -> the noise std each residual is divided by
  offsets: true           # estimate each trial's start offset from q_d(0) (rad per joint) alongside
  max_condition: 1.0e4    # refuse when the Jacobian, columns scaled to unit norm, is worse conditioned (or rank-deficient)
  flag_interval: 0.1      # flag an estimate whose ±2σ half-width exceeds this fraction of it as poorly identified
  max_nfev: 50            # the solver's budget of residual evaluations (each simulates every trial)

output:
  rerun: true          # write run.rrd (Rerun recording) beside the Parquet files
  histories: all       # errors.parquet keeps: all (every trial), last (the last trial), summary (none; summary.parquet only)
  progress: auto       # progress bar: auto (only on a terminal), always, never
  sinks:               # where each finished trial goes (flexilc/experiment/sinks.py): name -> a class and its parameters
    parquet: {_target_: flexilc.io.parquet.ParquetWriter, histories: "${output.histories}"}  # errors.parquet, summary.parquet
    rerun: {_target_: flexilc.io.rerun_log.RecordingWriter, enabled: "${output.rerun}"}      # run.rrd

hydra:
  job:
    name: flexilc
    chdir: false
    config:
      override_dirname:  # sweep folder names: what differs, without the keys that only shape the outputs
        exclude_keys: [output.rerun, output.histories, output.progress]
  run:
    dir: outputs/runs/${now:%Y-%m-%d_%H-%M-%S}_${flexilc_uid:}_${learner.name}_${scenario.name}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}_${flexilc_uid:}
    subdir: ${hydra.job.num}_${flexilc_dirname:${hydra.job.override_dirname}}  # what differs, filesystem-safe
