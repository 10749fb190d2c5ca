# The shipped small model, trained on the 2 CPU cores of a laptop:
#   aipparel data build --num 16000 --seed 0 --out out/gcdmm --edits-per-garment 2
#   aipparel train configs/default_cpu.yaml
# A 256-wide, 4-layer Llama decoder (vocabulary 795) reads the frozen
# all-MiniLM-L6-v2 sentence encoder's token states for its text and the frozen
# EfficientNet-Lite0's 4 x 4 feature grid for a picture, each through a trained
# projector; the paper's regression heads and value embeddings beside it.
data:
  shards: [out/gcdmm]
  train_split: train
  val_split: validation
  task_mix: {image: 3, description: 1, occasion: 1, image_text: 4, edit: 1}
  max_length: 1536
  batching: bucket
  bucket: 8
model:
  backbone: small_llama
  small: {hidden: 256, layers: 4, heads: 4}
  text_encoder: all-minilm-l6-v2
  text_max_tokens: 96
  image_encoder: efficientnet-lite0
  freeze_image_tower: true
  image_size: 256
  loop_starts: true
optim:
  lr: 8.0e-4
  betas: [0.9, 0.95]
  weight_decay: 0.0
  warmup_steps: 150
  schedule: cosine
  max_steps: 1000
  batch_size: 16
  grad_accum: 1
  clip: 1.0
  bf16: true            # only where the device has bf16 arithmetic (not AVX2 CPUs)
  seed: 0
log:
  out_dir: runs/default_cpu
  log_every: 10
  eval_every: 400
  val_batches: 8
  save_every: 100
  keep_last: 2
  num_render: 4
  render_max_tokens: 800
