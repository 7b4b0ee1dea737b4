# One CSV file per metric under <run_dir>/<run_name>/scalars/ (e.g. Train/mean_reward.csv: step,value).
_target_: torchrl.record.loggers.CSVLogger
