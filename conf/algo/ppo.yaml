# rsl_rl v1.0.2 PPO as used by legged_gym (docs/parity.md section 7). Every part of the
# training graph is a `_target_`: swap one from the command line, e.g.
#   algo.optimizer._target_=torch.optim.AdamW   algo/collector=torchrl   algo/update=cuda_graph
#   algo.value_estimator.timeout_bootstrap=rsl_rl
defaults:
  - collector: graphed          # graphed (one CUDA graph per rollout) | lean | torchrl
  - update: cuda_graph          # cuda_graph (GraphedPPOUpdate: eager on the CPU and under torchrun) | eager
  - _self_

# float32 matmuls of the actor, critic and their gradients on a GPU: highest (exact fp32) |
# high (TF32 tensor cores on Ampere+ GPUs: faster GEMMs, 10-bit mantissa inputs) | medium. The CPU always
# runs exact fp32. high: A1 flat, 300 iterations, seeds 0 and 1 learned the same as with highest on an H200
# (docs/results.md, "TF32"; scripts/reproduce_benchmarks.sh tf32)
matmul_precision: high

# what the actor reads: observation (the policy's: noisy, delayed, stacked; what a robot has) |
# critic_observation (privileged, needs env.critic_observation.enabled=true: a teacher, docs/distillation.md)
actor_observation: observation

# The memory in front of the actor's and the critic's MLP (rsl_rl's ActorCriticRecurrent; docs/recurrent.md)
policy:
  recurrent: none               # none | lstm | gru (checked by the schema, leggedrl/runtime/config.py)
  rnn_hidden: 256               # units per layer
  rnn_layers: 1

actor:
  _target_: leggedrl.models.make_actor
  _partial_: true               # obs_dim / action_dim come from the env
  recurrent: ${algo.policy}
  hidden_dims: [512, 256, 128]
  activation: elu
  init_std: 1.0
  std_parameterization: raw     # raw (rsl_rl: the parameter is the std) | log

critic:
  _target_: leggedrl.models.make_critic
  _partial_: true
  recurrent: ${algo.policy}
  hidden_dims: [512, 256, 128]
  activation: elu

value_estimator:
  _target_: leggedrl.objectives.TimeoutAwareGAE
  _partial_: true               # critic comes from above
  gamma: 0.99
  lmbda: 0.95
  timeout_bootstrap: exact      # exact (V(s_final)) | rsl_rl (V(s_t) approximation) | none
  average_gae: true             # advantages normalised over the whole batch, as rsl_rl

loss:
  _target_: leggedrl.objectives.RslClipPPOLoss
  _partial_: true
  clip_epsilon: 0.2
  clip_value: 0.2               # clipped value loss, same clip as the surrogate
  loss_critic_type: l2
  critic_coeff: 1.0
  entropy_coeff: 0.01
  normalize_advantage: false    # already normalised over the batch by the value estimator
  log_explained_variance: false # a diagnostic nothing logs: 6 operators (2 variances) per minibatch step

optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 1.0e-3
  fused: true                   # one kernel for all parameters instead of a dozen per step (same maths)

lr_scheduler:                   # null for a fixed learning rate
  _target_: torchrl.objectives.KLAdaptiveLR
  _partial_: true
  target_kl: 0.01
  factor: 1.5
  min_lr: 1.0e-5
  max_lr: 1.0e-2

update:                         # the class: algo/update group (eager | cuda_graph)
  num_epochs: 5
  num_minibatches: 4
  max_grad_norm: 1.0
  reshuffle_each_epoch: false   # rsl_rl reuses one permutation for all epochs
  compile_loss: auto            # auto (on a GPU) | true | false: torch.compile the loss and its gradient into fewer
                                # kernels; H200: the update 0.69-0.75x, training 1.06-1.07x, 12.5 s to compile on
                                # an empty cache (repaid after ~1,300 A1 rough iterations; docs/benchmarks.md)
  autocast: null                # null | bf16: the update's matmuls in bfloat16 (torch.autocast); the rollout,
                                # parameters and optimizer stay float32 (docs/config.md)
