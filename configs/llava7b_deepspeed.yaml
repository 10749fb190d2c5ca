# The paper's recipe (../shared/SPEC.md section 5, the original code's values):
# LLaVA-1.5-7B fine-tuned with DeepSpeed ZeRO-2 in bf16, AdamW lr 6e-4 (the paper
# says 5e-5), betas (0.9, 0.95), no weight decay, 100 warm-up steps then decay to
# zero, 12,750 steps of 80 samples, gradient clip 1.0; task mix image 0.3,
# description 0.1, occasion 0.1, image+text 0.4, editing 0.1.
#   accelerate launch --use_deepspeed --deepspeed_config_file configs/deepspeed_zero2.json \
#     --num_processes 8 -m aipparel.cli train configs/llava7b_deepspeed.yaml
# 80 samples a step on 8 GPUs: batch_size 10 per device, grad_accum 1.
data:
  shards: [out/gcdmm]
  task_mix: {image: 0.3, description: 0.1, occasion: 0.1, image_text: 0.4, edit: 0.1}
  max_length: 2048
  batching: bucket
model:
  backbone: models/llava-1.5-7b-hf   # a local Hugging Face LLaVA folder
  image_encoder: null                # LLaVA's own CLIP tower, frozen
  freeze_image_tower: true
  image_size: 336
optim:
  lr: 6.0e-4
  betas: [0.9, 0.95]
  weight_decay: 0.0
  warmup_steps: 100
  schedule: cosine
  max_steps: 12750
  batch_size: 10
  grad_accum: 1
  clip: 1.0
  bf16: true
log:
  out_dir: runs/llava7b
  log_every: 10
  eval_every: 500
  save_every: 500
  keep_last: 2
deepspeed: configs/deepspeed_zero2.json
