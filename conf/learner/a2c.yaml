# The multi-agent A2C every learned algorithm trains with: the one place of these values
# (hicms.algorithms.a2c.A2CConfig declares their types and checks them). An algorithm file takes this block
# through its defaults list and sets its name, kind and action structure.
# discount factor gamma (paper)
gamma: 0.99
# actor and critic learning rates alpha (paper: 2.5e-4 and 1e-4)
actor_lr: 2.5e-4
critic_lr: 1.0e-4
# slots per update |M| (paper: 72)
minibatch_slots: 72
# training episodes (paper: 500)
episodes: 500
# RMSprop smoothing and epsilon
rmsprop_alpha: 0.99
rmsprop_eps: 1.0e-5
# Polyak rate of the target critics after each update (1.0 = hard copy)
target_tau: 0.05
# the advantage W: td0 (the paper: the TD error on the target critic) or gae (TorchRL's GAE on it)
advantage: td0
# GAE's lambda (advantage=gae only; 0 is TD(0))
gae_lambda: 0.95
# standardise W over each stage's counted transitions of an update (the paper does not)
normalize_advantage: false
# entropy bonus (the paper uses none)
entropy_coef: 0.0
# gradient-norm clip per stage network
max_grad_norm: 10.0
# width of each of the 4 input branches and of the joint FC layer (the paper does not give them)
branch_width: 32
hidden_width: 64
# one parameter set per agent (false, the paper) or one per group (true)
share_params: false
# beyond the paper: before A2C, behaviour cloning of an expert's actions for this many episodes (the actor
# towards the expert's choices, the critic towards its values): none, cgr or cgr_station (under the
# hierarchy the expert's IDL is the TMS's auxiliary domain, its downlink or ISL the own domain and that BMS
# action; docs/model.md, "Learning")
imitate: none
imitation_episodes: 0
# steps of each actor and critic on each window of the expert's (supervised: a window may serve many)
imitation_epochs: 1
# beyond the paper, kickstarting (Schmitt et al. 2018): during A2C each actor's loss also holds the
# cross-entropy of the expert's (algorithm.imitate) choices on the states the learner visits, weighted
# kickstart_coef at the first A2C episode and decaying linearly to 0 over kickstart_decay_episodes (0: kept
# at kickstart_coef throughout); 0 leaves A2C as the paper's
kickstart_coef: 0.0
kickstart_decay_episodes: 0
