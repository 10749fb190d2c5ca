data:
  shards:
  - out/gcdmm
  train_split: train
  val_split: validation
  task_mix:
    image: 3.0
    description: 1.0
    occasion: 1.0
    image_text: 4.0
    edit: 1.0
  max_length: 1536
  batching: bucket
  bucket: 8
  feature_cache: null
  skip_flagged: true
model:
  backbone: small_llama
  small:
    hidden: 256
    layers: 4
    heads: 4
    intermediate: null
  text_encoder: all-minilm-l6-v2
  text_max_tokens: 96
  image_encoder: efficientnet-lite0
  freeze_image_tower: true
  image_size: 256
optim:
  lr: 0.0008
  betas:
  - 0.9
  - 0.95
  weight_decay: 0.0
  warmup_steps: 150
  schedule: cosine
  max_steps: 1000
  batch_size: 16
  grad_accum: 1
  clip: 1.0
  bf16: true
  seed: 0
  regression_weight: 0.1
log:
  out_dir: runs/default_cpu
  log_every: 10
  eval_every: 400
  val_batches: 8
  save_every: 100
  keep_last: 2
  num_render: 4
  render_max_tokens: 800
  tensorboard: true
deepspeed: null
