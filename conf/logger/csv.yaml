# TorchRL CSVLogger: one CSV file per metric under the run folder
backend: csv
# wandb's keys (conf/logger/wandb.yaml), unread by this backend
project: null
group: null
tags: []
mode: offline
