# TensorBoard event files under <run_dir>/<run_name>/: `tensorboard --logdir logs/`.
_target_: torchrl.record.loggers.TensorboardLogger
