# Weights & Biases through TorchRL's WandbLogger (log_dir and the run's name come from train.py).
# offline (default): no account, no network; files under <run_dir>/wandb, upload later with
# `wandb sync <run_dir>/wandb/offline-run-*`. Live: logger.offline=false with WANDB_API_KEY set.
_target_: torchrl.record.loggers.WandbLogger
_convert_: all          # plain lists/dicts for wandb.init
offline: true
project: leggedrl
entity: null            # the keys below go to wandb.init
group: null
tags: []
