# hicms: one configuration for export, training, evaluation and the paper's experiments.
defaults:
  # which domains fly and how they pair (k2..k6 from the paper, mega beyond it)
  - scenario: k3
  # the earth-station network
  - ground: estrack
  # mission load: common missions only (Mode 1) or with burst missions (Mode 2)
  - mode: common
  # the scheduling algorithm: hicms, idms, icms, ncms, bts, cgr (cgr_station: beyond ION, docs/model.md)
  - algorithm: hicms
  # link, station and satellite faults drawn per episode (beyond the paper): none, light or heavy
  - faults: none
  # where metrics go: csv, wandb or tensorboard
  - logger: csv
  - _self_

# master seed: mission draws, network initialisation, exploration
seed: 0
# torch device for the contact plan, the environment and the models (cpu or cuda)
device: cpu
# torch intra-op threads; the simulator's ops are many and small, so one thread is fastest on a small machine
# (5x faster than two on a busy 2-core machine); null keeps torch's default
torch_threads: 1

time:
  # start of slot 0 (the paper's STK window)
  epoch_utc: "2022-10-15T04:00:00Z"
  # slot length tau in seconds
  slot_s: 100.0
  # slots per planning cycle T (216 x 100 s = 6 h)
  n_slots: 216

geometry:
  # Walker propagation: kepler (two-body) or j2 (secular J2 drift of RAAN, perigee and mean anomaly)
  propagator: j2
  # an SGL exists when the satellite is at least this high above the station's horizon
  elevation_mask_deg: 10.0
  # SRR: a line of sight must clear the Earth's radius plus this margin (atmosphere)
  los_margin_km: 80.0
  # sunlight is integrated over this many sub-steps per slot
  sunlight_substeps: 10

# ISL/IDL link budget (paper's Cs^t); rates are clipped to [min_rate_mbps, max_rate_mbps]
links:
  # P_sst, the satellite's ISL transmit power
  tx_power_w: 20.0
  # Ka-band carrier
  frequency_hz: 2.6e10
  # 0.3 m dishes at 26 GHz
  tx_gain_dbi: 35.0
  rx_gain_dbi: 35.0
  # system noise temperature T_n
  noise_temperature_k: 500.0
  # BPSK at a bit error rate of 1e-5
  ebn0_required_db: 9.6
  # link margin M
  margin_db: 3.0
  # the paper's stated range of ISL/IDL rates
  min_rate_mbps: 80.0
  max_rate_mbps: 160.0

# satellite-ground link (paper's Ce^t)
sgl:
  # fixed (the paper's simulations) or shannon
  model: fixed
  # the fixed SGL rate (swept in one of the paper's figures)
  fixed_rate_mbps: 60.0
  # Shannon model parameters (X band)
  tx_power_w: 20.0
  frequency_hz: 8.2e9
  bandwidth_hz: 2.0e7
  tx_gain_dbi: 6.0
  rx_gain_dbi: 45.0
  propagation_loss_db: 3.0
  noise_temperature_k: 300.0

missions:
  # poisson: seeded Poisson arrivals per satellite and slot; exact: each domain's total exactly, spread uniformly
  generation: poisson
  priority:
    # mission attributes from most to least important; 0-1 pairwise scoring turns this order into weights W_f
    attribute_order: [delay_tolerance, arrival_rate, data_volume]
    # quantitative values V_f per mission type (higher = more urgent); defaults give P(NM) > P(CM) > P(OM)
    values:
      CM: {delay_tolerance: 2.0, arrival_rate: 3.0, data_volume: 2.0}
      OM: {delay_tolerance: 1.0, arrival_rate: 1.0, data_volume: 1.0}
      NM: {delay_tolerance: 3.0, arrival_rate: 2.0, data_volume: 3.0}

resources:
  # storage B_max and battery E_max of non-cross-domain and cross-domain satellites
  ncs_storage_gbit: 60.0
  cs_storage_gbit: 120.0
  ncs_battery_kj: 100.0
  cs_battery_kj: 200.0
  # P_set, P_sst, P_sr, P_o, P_h
  sgl_tx_power_w: 20.0
  isl_tx_power_w: 20.0
  rx_power_w: 10.0
  nominal_power_w: 5.0
  harvest_power_w: 20.0
  # eta, the battery's maximum depth of discharge: E_min = (1 - eta) E_max
  depth_of_discharge: 0.75
  # battery at reset, as a fraction of E_max
  initial_battery_fraction: 1.0

env:
  # independent scenarios (mission draws) simulated side by side
  batch_size: 1
  # hierarchical (HICMS), independent (IDMS), direct (NCMS), flat (ICMS); algorithms set this
  action_structure: ${algorithm.action_structure}
  # rewards are volumes divided by this (one slot of the 60 Mbps SGL = 6 Gbit), then clipped to [-2, 2]
  reward_scale_gbit: 6.0
  # raise on an out-of-range or masked action (one check per step); false trusts the policy's masks
  check_actions: true
  # the CS's TMS state (hierarchical only): mean (the paper: mean of the BMS joint state, then the IDL
  # partners) or own_and_mean (the CS's own state first: see docs/RESULTS.md on why HICMS stops using IDLs)
  tms_state: mean
  # individual (the paper: each agent's Pr - Pe) or team (every agent: the scenario's delivered minus rejected
  # volume per satellite, beyond the paper)
  reward: individual
  # the relay credit of eq. BMS_pro / TMS_pro (docs/model.md, "State, actions and rewards"): store_forward
  # (the default: a later downlink by the chosen relay, under the paper's conditions, is credited to the relay
  # decision that earned it), same_slot (a downlinking relay sends on in the same slot what it accepted; the
  # sender is credited under the paper's conditions), none (the paper's same-slot X~ under one hop per slot:
  # always 0) or unconditional (an origin is credited whenever anyone downlinks a mission it originated: the
  # earlier readings' archived results, conf/variant/today.yaml)
  relay_credit: store_forward
  # when the TMS may choose an auxiliary domain (hierarchical only): no_station (the default: only while the
  # CS has no station in view, when the paper's TMS_pro can pay an auxiliary domain) or always (whenever its
  # IDL is feasible, the paper's A_TMS)
  tms_aux_when: no_station
  # what each entity of an observation shows: paper (B~, E~, Ce~, Rs~: storage, energy, SGL rate, remaining
  # survival), lookahead (beyond the paper: also the slots to the satellite's next station contact in the
  # contact plan, which CGR plans on too; under faults the plan's, not the realized one: docs/model.md) or
  # station_state (beyond the paper: the slots to its next contact with a station that is up now) or route
  # (beyond the paper: the slots to the earliest delivery of data held there over CGR's routes, without the stations
  # down now)
  observation: paper

train:
  # scenarios simulated side by side per rollout; episodes are counted over all of them
  envs: 4
  # total training episodes
  episodes: ${algorithm.episodes}
  # save a checkpoint every this many episode rounds (a round = one episode of every parallel scenario)
  checkpoint_every: 5
  # continue from the run folder's checkpoint.pt; a job that already finished keeps its result
  resume: false
  # a folder of earlier results (e.g. docs/runs): a job whose whole configuration matches one of them takes
  # its result instead of running (hicms.experiment.job_identity); null = always run
  reuse_from: null
  # run folder; null = Hydra's output directory
  out_dir: null
  # show a progress bar
  progress: true

eval:
  # evaluation episodes, each its own mission draw
  episodes: 3
  # seed of the first evaluation episode (kept apart from training seeds)
  seed: 1000
  # greedy (argmax) actions for learned policies instead of sampling
  deterministic: false
  # JSON output file; null = <run folder>/eval.json
  out: null
  # sections in which a checkpoint's training may differ from this evaluation (cross-evaluation, recorded in
  # the result), from mode, missions, resources, faults, sgl, links, geometry, ground, time; [] = none
  allow_changed: []

# a checkpoint to evaluate (python -m hicms.evaluate ... checkpoint=PATH)
checkpoint: null

export:
  # where python -m hicms.export writes contact_plan.npz and contact_plan.txt
  dir: outputs/contact_plan

# python -m hicms.bound: an LP upper bound on completed missions for the missions env.reset(seed=seed) draws
bound:
  # JSON output file; null = <Hydra run folder>/bound.json
  out: null
  # paths (column generation over routes: the exact LP relaxation) or arcs (arc flows per commodity group)
  method: paths
  # also solve the exact ILP (integer missions, binary link choices) with HiGHS's MIP solver: tiny scenarios only
  ilp: false
  # arcs only: a commodity groups a class's missions created within max(1, floor(share * survival)) slots;
  # 0 = one slot (exact), larger = fewer commodities and a looser bound (deadlines are stretched)
  window_share: 0.0
  # arcs only: HiGHS's LP algorithm (ipx interior point, simplex, pdlp, choose)
  solver: ipx
  # paths only: HiGHS's algorithm for the master LP each round: simplex (continues from the last basis) or ipx
  # (interior point without crossover, from scratch: central duals, fewer and cheaper rounds where resources
  # are scarce; docs/bound.md, "Limits")
  master: simplex
  # paths only: stop column generation once certified bound - master objective <= this (missions)
  gap: 0.01
  # paths only: or once it is within this share of the bound (a certified early stop; 0 = off)
  rel_gap: 0.0
  # paths only: Wentges smoothing of the duals routes are priced at, alpha in [0, 1) (0 = the master's own)
  smoothing: 0.0
  # paths only: a Lagrangian warm start after the first round, at most this many subgradient steps on the
  # links' prices (each a pricing, about a second at K = 3); its certificates are bounds and its routes join
  # the master. It pays where downlink capacity alone binds (docs/bound.md, "Limits"); 0 = off
  link_price_steps: 0
  # paths only: a primal start where links or storage are scarce: besides each source's fastest route, the
  # sources routed in creation order on the links and storage the routes before them leave, each slot's
  # leftovers routed again up to this many times (docs/bound.md, "Certificate and column generation"); 0 = the
  # fastest routes alone
  residual_passes: 8
  # paths only: at most this many rounds of column generation (the bound stays certified if it stops early)
  max_rounds: 200
  # wall-clock limit of the solver in seconds
  time_limit_s: 3600.0
  # ILP: relative MIP gap at which HiGHS stops (0 = prove optimality)
  mip_rel_gap: 0.0
  # HiGHS threads; null = HiGHS's default
  threads: null
  # print HiGHS's log and each column-generation round
  log: false

# a paper figure or table as a multirun sweep: conf/experiment/*.yaml set it, python -m hicms.report reads it
experiment:
  # the experiment's name (its conf/experiment file); null outside a sweep
  name: null
  # the paper figure or table it reproduces (the report's plot title)
  title: null
  # config key on the x axis (e.g. sgl.fixed_rate_mbps), or episode for training curves (MCR per episode)
  x: null
  # x-axis label of the report's plots
  x_label: null
  # what the report shows against x: evaluation episode fields (completed, mcr, ...), per_domain.D2.delivered
  metrics: null
  # config key whose values split a plot into panels (e.g. mode.name); null = one panel
  panel: null
  # the report's plots, name -> algorithms drawn (the paper draws some sweeps twice); null = one plot
  plots: null
  # seed s is evaluated on draws eval.seed + s * stride + i (its algorithms share them); 0 = one set for all
  eval_seed_stride: 100

hydra:
  # the run or sweep folder is checked (a folder, writable) before Hydra makes it
  callbacks:
    output_folders:
      _target_: hicms.cli.OutputFolders
  run:
    dir: outputs/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
