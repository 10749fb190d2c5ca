# The shipped small model, trained on the 2 CPU cores of a laptop
# (aipparel train configs/default_cpu.yaml). Sizes follow ../shared/notes/cpu_budget.md:
# a 256/4 Llama trains at about 6.6k tokens/s in bf16 on two cores.
data:
  shards: [out/gcdmm]
  train_split: train
  val_split: validation
  task_mix: {image: 3, description: 1, occasion: 1, image_text: 4, edit: 1}
  max_length: 2048
  batching: bucket
model:
  backbone: small_llama
  small: {hidden: 256, layers: 4, heads: 4}
  image_encoder: efficientnet-lite0
  freeze_image_tower: true
  image_size: 224
optim:
  lr: 6.0e-4
  betas: [0.9, 0.95]
  weight_decay: 0.0
  warmup_steps: 100
  schedule: cosine
  max_steps: 6000
  batch_size: 16
  grad_accum: 1
  clip: 1.0
  bf16: true
  seed: 0
log:
  out_dir: runs/default_cpu
  log_every: 10
  eval_every: 250
  save_every: 250
  keep_last: 3
  num_render: 4
