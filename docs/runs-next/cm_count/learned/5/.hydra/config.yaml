scenario:
  domains:
    D1:
      resembles: 'Iridium: Walker star 86.4:66/6/2 at 780 km'
      source_note: Walker star 86.4:66/6/2 is Iridium's published pattern (Walker
        constellation literature); planes span 180 deg, no ISLs across the counter-rotating
        seam
      constellation:
        source: walker
        planes: 6
        sats_per_plane: 11
        altitude_km: 780.0
        inclination_deg: 86.4
        pattern: star
        phasing: 2
        raan_spread_deg: null
        raan_offset_deg: 0.0
        eccentricity: 0.0
        arg_perigee_deg: 0.0
        tle_file: null
        shell_tolerance_km: 10.0
        shell_tolerance_deg: 3.0
        stale_days: 14.0
        max_age_days: 365.0
      name: D1
      mission_type: CM
      missions:
        common_total: 7920
        volume_gbit: 1.0
        survival_slots: 18
    D2:
      resembles: TOPEX/Poseidon-Jason orbit (1336 km, 66 deg); no real 48-satellite
        system flies it
      source_note: 'delta pattern 66:48/8/1 is our choice: F=1 is the smallest phasing
        that staggers adjacent planes'
      constellation:
        source: walker
        planes: 8
        sats_per_plane: 6
        altitude_km: 1336.0
        inclination_deg: 66.0
        pattern: delta
        phasing: 1
        raan_spread_deg: null
        raan_offset_deg: 0.0
        eccentricity: 0.0
        arg_perigee_deg: 0.0
        tle_file: null
        shell_tolerance_km: 10.0
        shell_tolerance_deg: 3.0
        stale_days: 14.0
        max_age_days: 365.0
      name: D2
      mission_type: OM
      missions:
        common_total: 1824
        volume_gbit: 3.0
        survival_slots: 72
    D3:
      resembles: 'GLONASS: Walker delta 64.8:24/3/1 at 19100 km'
      source_note: GLONASS's nominal 24-slot constellation is the Walker delta 64.8:24/3/1
        (GLONASS ICD, slot layout)
      constellation:
        source: walker
        planes: 3
        sats_per_plane: 8
        altitude_km: 19100.0
        inclination_deg: 64.8
        pattern: delta
        phasing: 1
        raan_spread_deg: null
        raan_offset_deg: 0.0
        eccentricity: 0.0
        arg_perigee_deg: 0.0
        tle_file: null
        shell_tolerance_km: 10.0
        shell_tolerance_deg: 3.0
        stale_days: 14.0
        max_age_days: 365.0
      name: D3
      mission_type: NM
      missions:
        common_total: 4800
        volume_gbit: 0.5
        survival_slots: 6
  name: k3
  description: 3 domains (D1..D3)
  auxiliary_pairs: null
  epoch_utc: null
ground:
  name: estrack
  stations_file: estrack.csv
  stations: []
  antennas_per_station: null
mode:
  name: common
  burst:
    enabled: false
    share: 0.0
    rate_per_sat_slot: null
    rate_on_top: false
    survival_slots: 3
    volume_gbit: 1.0
algorithm:
  gamma: 0.99
  actor_lr: 0.00025
  critic_lr: 0.0001
  minibatch_slots: 72
  episodes: 500
  rmsprop_alpha: 0.99
  rmsprop_eps: 1.0e-05
  target_tau: 0.05
  advantage: td0
  gae_lambda: 0.95
  normalize_advantage: false
  entropy_coef: 0.0
  max_grad_norm: 10.0
  branch_width: 32
  hidden_width: 64
  share_params: false
  imitate: none
  imitation_episodes: 0
  imitation_epochs: 1
  kickstart_coef: 0.0
  kickstart_decay_episodes: 0
  name: hicms
  kind: learned
  action_structure: hierarchical
faults:
  name: none
  intensity: 1.0
  isl:
    mean_up_h: 0.0
    mean_down_min: 30.0
  idl:
    mean_up_h: 0.0
    mean_down_min: 30.0
  station:
    mean_up_h: 0.0
    mean_down_min: 30.0
  safe_mode:
    mean_up_h: 0.0
    mean_down_min: 30.0
  rain:
    mean_clear_h: 0.0
    mean_rain_min: 30.0
    rate_factor: 0.5
logger:
  backend: csv
  project: null
  group: ${experiment.name}
  tags: []
  mode: offline
seed: 2
device: cpu
torch_threads: 1
time:
  epoch_utc: '2022-10-15T04:00:00Z'
  slot_s: 100.0
  n_slots: 216
geometry:
  propagator: j2
  elevation_mask_deg: 10.0
  los_margin_km: 80.0
  sunlight_substeps: 10
links:
  tx_power_w: 20.0
  frequency_hz: 26000000000.0
  tx_gain_dbi: 35.0
  rx_gain_dbi: 35.0
  noise_temperature_k: 500.0
  ebn0_required_db: 9.6
  margin_db: 3.0
  min_rate_mbps: 80.0
  max_rate_mbps: 160.0
sgl:
  model: fixed
  fixed_rate_mbps: 60.0
  tx_power_w: 20.0
  frequency_hz: 8200000000.0
  bandwidth_hz: 20000000.0
  tx_gain_dbi: 6.0
  rx_gain_dbi: 45.0
  propagation_loss_db: 3.0
  noise_temperature_k: 300.0
missions:
  generation: poisson
  priority:
    attribute_order:
    - delay_tolerance
    - arrival_rate
    - data_volume
    values:
      CM:
        delay_tolerance: 2.0
        arrival_rate: 3.0
        data_volume: 2.0
      OM:
        delay_tolerance: 1.0
        arrival_rate: 1.0
        data_volume: 1.0
      NM:
        delay_tolerance: 3.0
        arrival_rate: 2.0
        data_volume: 3.0
resources:
  ncs_storage_gbit: 60.0
  cs_storage_gbit: 120.0
  ncs_battery_kj: 100.0
  cs_battery_kj: 200.0
  sgl_tx_power_w: 20.0
  isl_tx_power_w: 20.0
  rx_power_w: 10.0
  nominal_power_w: 5.0
  harvest_power_w: 20.0
  depth_of_discharge: 0.75
  initial_battery_fraction: 1.0
env:
  batch_size: 1
  action_structure: ${algorithm.action_structure}
  reward_scale_gbit: 6.0
  check_actions: true
  tms_state: mean
  reward: individual
  relay_credit: store_forward
  tms_aux_when: no_station
  observation: paper
train:
  envs: 4
  episodes: ${algorithm.episodes}
  checkpoint_every: 5
  resume: true
  reuse_from: /work/main/docs
  out_dir: null
  progress: false
eval:
  episodes: 5
  seed: 1000
  deterministic: false
  out: null
  allow_changed: []
checkpoint: null
export:
  dir: outputs/contact_plan
bound:
  out: null
  method: paths
  ilp: false
  window_share: 0.0
  solver: ipx
  master: simplex
  gap: 0.01
  rel_gap: 0.0
  smoothing: 0.0
  link_price_steps: 0
  residual_passes: 8
  max_rounds: 200
  time_limit_s: 3600.0
  mip_rel_gap: 0.0
  threads: null
  log: false
experiment:
  name: cm_count
  title: Completed missions and the CM share of D2's offloads vs number of CMs
  x: scenario.domains.D1.missions.common_total
  x_label: CMs per cycle (D1)
  metrics:
  - completed
  - per_domain.D2.cm_share_of_delivered
  panel: null
  plots: null
  eval_seed_stride: 100
