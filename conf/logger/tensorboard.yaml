# TorchRL TensorboardLogger: event files under the run folder
backend: tensorboard
# wandb's keys (conf/logger/wandb.yaml), unread by this backend
project: null
group: null
tags: []
mode: offline
