# Weights & Biases. offline (default): no account, no network; files under the run dir, sync later
# with `wandb sync <run_dir>/wandb/offline-run-*`. online: set WANDB_API_KEY. disabled: console only.
mode: offline          # offline | online | disabled
project: leggedrl
entity: null
group: null
tags: []
