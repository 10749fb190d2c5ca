"""The AIpparel model: a Hugging Face language model that writes sewing patterns.

It composes

- a *backbone*: any ``AutoModelForCausalLM`` (a small Llama built from a config
  by default) or a ``LlavaForConditionalGeneration`` (CLIP tower + projector +
  language model, e.g. llava-1.5-7b-hf from a local folder), whose vocabulary is
  extended by the 122 pattern tokens (new rows initialised to the mean of the
  existing ones, the paper's intent);
- two regression heads, 2-layer MLPs ``D -> D -> 8`` (edges) and ``D -> D -> 7``
  (MOVE), that read the final-layer hidden state at the position that *predicts*
  a command token (the token before it);
- two positional-embedding MLPs ``2 -> D -> D`` (an edge's end point) and
  ``7 -> D -> D`` (a panel's universal translation + quaternion) whose output is
  added to the command token's input embedding; their inputs are quantised to 256
  levels ([-4, 4] normalised for points and translations, [-1, 1] for
  quaternions). Training feeds the ground truth, generation the regressed values.

The last layers of the heads and of the embedding MLPs start at zero (the paper's
intent; the original code never called its initialiser). Vision parts are frozen
unless asked otherwise.

Loss = cross-entropy on the answer tokens + ``regression_weight`` (0.1) x the sum,
over the command types (MOVE, LINE, CURVE, ...), of the mean squared L2 error of
the supervised channels of that type, on the answer pattern only.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.starts import FILE_NAME as STARTS_FILE
from aipparel.tokenizer.stats import EDGE_RANGE, QUANT_LEVELS, QUAT_RANGE

CONFIG_NAME = "aipparel_config.json"
HEADS_NAME = "aipparel_heads.safetensors"


@dataclass
class AIpparelConfig:
    hidden_size: int
    regression_weight: float = 0.1
    quant_levels: int = QUANT_LEVELS
    freeze_vision: bool = True
    backbone_class: str = "AutoModelForCausalLM"
    image_token: str | None = None
    n_image_tokens: int = 0
    image_encoder: str | None = None  # "efficientnet-lite0" for a backbone without vision
    image_size: int = 256
    image_pool: int = 2
    text_encoder: str | None = None  # "all-minilm-l6-v2": a frozen sentence encoder reads the text
    text_token: str | None = None
    text_max_tokens: int = 64
    stitch_seed: int = 0
    extra: dict = field(default_factory=dict)


def _right_padded(attention_mask: torch.Tensor | None) -> bool:
    """Whether every row's real tokens come first and its padding (if any) last."""
    if attention_mask is None:
        return True
    m = attention_mask.bool()
    return bool((m[:, :-1] | ~m[:, 1:]).all())


def _mlp(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    mlp = nn.Sequential(nn.Linear(d_in, d_hidden), nn.ReLU(), nn.Linear(d_hidden, d_out))
    nn.init.zeros_(mlp[2].weight)  # zero-initialised last layer: starts as a no-op
    nn.init.zeros_(mlp[2].bias)
    return mlp


def quantize_torch(
    z: torch.Tensor, lo: float, hi: float, levels: int = QUANT_LEVELS
) -> torch.Tensor:
    """Bin centres of ``z`` clipped to [lo, hi] (NaN -> the middle bin)."""
    z = torch.nan_to_num(z, nan=0.0, posinf=hi, neginf=lo).clamp(lo, hi)
    width = (hi - lo) / levels
    idx = torch.floor((z - lo) / width).clamp(0, levels - 1)
    return lo + (idx + 0.5) * width


def init_new_embeddings(backbone, n_old: int) -> None:
    """New token rows (input and, when untied, output) = the mean of the old rows."""
    for emb in (backbone.get_input_embeddings(), backbone.get_output_embeddings()):
        if emb is None or emb.weight.shape[0] <= n_old:
            continue
        with torch.no_grad():
            emb.weight[n_old:] = emb.weight[:n_old].mean(dim=0, keepdim=True)


class DeferredBackbone(nn.Module):
    """A saved causal LM read from its folder the first time something uses it.

    Importing transformers' model classes takes seconds, and most answers of the
    shipped model are designs that never run the decoder, so
    :meth:`AIpparelModel.from_pretrained` with ``defer_backbone=True`` (what
    ``aipparel generate`` uses) puts this in the backbone's place. Any attribute
    of the language model (``get_input_embeddings``, ``config``, a call) loads it
    and hands it on; it then lives here as ``.model``, on the device and in the
    floating type this module was last moved to, in its training mode.
    """

    def __init__(self, folder: str | os.PathLike, dtype=None):
        super().__init__()
        folder = Path(folder)
        cfg = json.loads((folder / "config.json").read_text())
        self.folder = folder
        self.dtype_on_load = dtype
        self.vocab_size = int(cfg["vocab_size"])
        self.hidden_size = int(cfg["hidden_size"])
        # moves with .to(...) and .half(), so that a later load goes where the model went
        self.register_buffer("_anchor", torch.zeros(0), persistent=False)

    @property
    def loaded(self) -> bool:
        return "model" in self._modules

    def load(self) -> nn.Module:
        if not self.loaded:
            net = _load_backbone(self.folder, "AutoModelForCausalLM", self.dtype_on_load)
            anchor = self._anchor
            net = net.to(anchor.device)
            if self.dtype_on_load is None and anchor.dtype != torch.float32:
                net = net.to(anchor.dtype)
            net.train(self.training)
            self._modules["model"] = net
        return self._modules["model"]

    def forward(self, *args, **kwargs):
        return self.load()(*args, **kwargs)

    def __getattr__(self, name: str):
        try:
            return super().__getattr__(name)
        except AttributeError:
            if name.startswith("_") or name in ("model", "folder"):
                raise
            return getattr(self.load(), name)


class AIpparelModel(nn.Module):
    def __init__(
        self,
        backbone,
        tokenizer,
        config: AIpparelConfig | None = None,
        *,
        init_new_tokens: bool = True,
    ):
        super().__init__()
        self.tokenizer = tokenizer  # a PatternTokenizer
        n_vocab = len(tokenizer.text)
        deferred = isinstance(backbone, DeferredBackbone) and not backbone.loaded
        if deferred:
            if backbone.vocab_size != n_vocab:
                raise ValueError(
                    f"{backbone.folder}: {backbone.vocab_size} token embeddings for a "
                    f"vocabulary of {n_vocab}"
                )
            d = backbone.hidden_size
        else:
            n_old = backbone.get_input_embeddings().weight.shape[0]
            if n_old != n_vocab:
                backbone.resize_token_embeddings(n_vocab, mean_resizing=False)
                if init_new_tokens and n_vocab > n_old:
                    init_new_embeddings(backbone, n_old)
            d = backbone.get_input_embeddings().weight.shape[1]
        self.backbone = backbone
        self.config = config or AIpparelConfig(
            hidden_size=d, backbone_class=type(backbone).__name__
        )
        self.config.hidden_size = d
        self.edge_head = _mlp(d, d, V.N_CHANNELS)
        self.move_head = _mlp(d, d, 7)
        self.edge_embed = _mlp(2, d, d)
        self.move_embed = _mlp(7, d, d)
        ids = tokenizer.token_ids
        self.move_id = ids[V.MOVE]
        cmd_ids = [ids[c] for c in V.EDGE_CHANNELS]
        self.register_buffer(
            "command_ids", torch.tensor(cmd_ids, dtype=torch.long), persistent=False
        )
        # MOVE predictions are residuals around "no rotation, mean translation", so a
        # zero-initialised head starts at a valid placement rather than a zero quaternion
        identity = tokenizer.normalise_move(
            np.array([*tokenizer.stats.translation_shift, 0.0, 0.0, 0.0, 1.0])
        )
        self.register_buffer(
            "move_bias", torch.tensor(identity, dtype=torch.float32), persistent=False
        )
        # the normalised origin: the end point of a closing command
        origin = (0.0 - torch.tensor(tokenizer.stats.vertex_shift)) / torch.tensor(
            tokenizer.stats.vertex_scale
        )
        self.register_buffer("origin", origin.float(), persistent=False)
        if self.config.image_encoder is not None and not self.config.image_token:
            from aipparel.model.prompts import IMAGE_TOKEN

            self.config.image_token = IMAGE_TOKEN  # the placeholder the prompts write
        self.image_token_id = (
            tokenizer.text.convert_tokens_to_ids(self.config.image_token)
            if self.config.image_token
            else None
        )
        self.vision = None
        self.projector = None
        if self.config.image_encoder is not None and not self.is_llava:
            from aipparel.model.vision import FrozenEfficientNet, image_token_count, projector

            if self.config.image_encoder != "efficientnet-lite0":
                raise ValueError(
                    f"unknown image encoder {self.config.image_encoder!r} (efficientnet-lite0)"
                )
            self.vision = FrozenEfficientNet(self.config.image_pool)
            self.projector = projector(d)
            self.config.n_image_tokens = image_token_count(
                self.config.image_size, self.config.image_pool
            )
        self.text_tower = None
        self.planner = None  # the garment planner (aipparel.model.planner), where one is saved
        self.stitch_table = None  # its stitch plans (aipparel.model.stitches), where saved
        self.keeper = None  # the edit keeper (aipparel.model.keeper), where saved
        self.designer = None  # the garment designer (aipparel.model.designer), where saved
        self.design_reader = None  # an edit source's design (aipparel.model.designer)
        self.design_editor = None  # an edit's result design (aipparel.model.designer)
        self.picture_reader = None  # design features of a picture (aipparel.model.picture_reader)
        self.text_projector = None
        self.text_token_id = None
        if self.config.text_encoder is not None:
            from aipparel.model.text_encoder import (
                NAME,
                TEXT_TOKEN,
                FrozenMiniLM,
                text_projector,
            )

            if self.config.text_encoder != NAME:
                raise ValueError(f"unknown text encoder {self.config.text_encoder!r} ({NAME})")
            self.config.text_token = self.config.text_token or TEXT_TOKEN
            self.text_token_id = tokenizer.text.convert_tokens_to_ids(self.config.text_token)
            self.text_tower = FrozenMiniLM(self.config.text_max_tokens)
            self.text_projector = text_projector(d)
        if self.config.freeze_vision:
            self.freeze_vision()

    # the frozen towers come with their packages: checkpoints leave them out
    _TOWERS = ("vision.", "text_tower.")

    def state_dict(self, *args, **kwargs):
        state = super().state_dict(*args, **kwargs)
        prefix = kwargs.get("prefix", "")
        for k in [k for k in state if k[len(prefix) :].startswith(self._TOWERS)]:
            del state[k]
        return state

    def load_state_dict(self, state_dict, strict: bool = True, assign: bool = False):
        full = dict(state_dict)
        for k, v in super().state_dict().items():
            if k.startswith(self._TOWERS):
                full.setdefault(k, v)
        return super().load_state_dict(full, strict=strict, assign=assign)

    def text_token_count(self, text: str) -> int:
        """The ``<text>`` placeholders a prompt needs for ``text`` (0 without a text encoder)."""
        return 0 if self.text_tower is None else self.text_tower.count(text)

    # ------------------------------------------------------------------ parts
    @property
    def is_llava(self) -> bool:
        if isinstance(self.backbone, DeferredBackbone):
            return False  # only a causal LM is deferred
        return hasattr(self.backbone, "get_image_features")

    def freeze_vision(self) -> None:
        if isinstance(self.backbone, DeferredBackbone):
            return  # a causal LM has no vision parts
        inner = getattr(self.backbone, "model", self.backbone)
        for name in ("vision_tower", "multi_modal_projector"):
            part = getattr(inner, name, None)
            if part is not None:
                for p in part.parameters():
                    p.requires_grad_(False)

    def image_features(
        self, pixel_values: torch.Tensor | None, encoder_features: torch.Tensor | None = None
    ) -> torch.Tensor:
        """(B, N, D) projected image features (LLaVA's tower + projector, or the
        frozen PyPI encoder + this model's projector). ``encoder_features``: the
        frozen encoder's own output (B, N, 1280), computed once and cached by the
        trainer, in place of the pictures."""
        if self.vision is not None:
            if encoder_features is None:
                encoder_features = self.vision(pixel_values)
            return self.projector(encoder_features.to(self.projector[0].weight.dtype))
        if encoder_features is not None:
            raise ValueError("encoder features need the frozen image encoder (image_encoder=...)")
        if not self.is_llava:
            raise ValueError(
                "this model has no image encoder (use a LLaVA backbone or image_encoder=...)"
            )
        cfg = self.backbone.config
        feats = self.backbone.get_image_features(
            pixel_values=pixel_values,
            vision_feature_layer=cfg.vision_feature_layer,
            vision_feature_select_strategy=cfg.vision_feature_select_strategy,
        )
        if hasattr(feats, "pooler_output") and not torch.is_tensor(feats):
            feats = feats.pooler_output
        if isinstance(feats, (list, tuple)):
            feats = torch.stack(list(feats))
        return feats

    def predict_move(self, hidden: torch.Tensor) -> torch.Tensor:
        """(..., 7) normalised MOVE values from hidden states."""
        return self.move_head(hidden).float() + self.move_bias

    def _is_command(self, ids: torch.Tensor) -> torch.Tensor:
        return torch.isin(ids, self.command_ids)

    def position_embedding(
        self, ids: torch.Tensor, params: torch.Tensor, param_mask: torch.Tensor
    ) -> torch.Tensor:
        """(B, L, D): the embedding of each command token's values (zero elsewhere).
        The MLPs run on the command positions only (a few in ten of a sequence)."""
        dtype = self.edge_embed[0].weight.dtype
        out = torch.zeros((*ids.shape, self.config.hidden_size), dtype=dtype, device=ids.device)
        edge = self._is_command(ids)
        if edge.any():
            p, m = params[edge].to(dtype), param_mask[edge]
            end = torch.where(m[:, 0:1], p[:, 0:2], self.origin.to(dtype))
            # under autocast the MLPs answer in bf16: the buffer keeps the weights' type
            out[edge] = self.edge_embed(quantize_torch(end, *EDGE_RANGE)).to(dtype)
        move = ids == self.move_id
        if move.any():
            p = params[move].to(dtype)
            q = torch.cat(
                [quantize_torch(p[:, 0:3], *EDGE_RANGE), quantize_torch(p[:, 3:7], *QUAT_RANGE)],
                dim=-1,
            )
            out[move] = self.move_embed(q).to(dtype)
        return out

    def embed(
        self,
        ids,
        params,
        param_mask,
        pixel_values=None,
        image_positions=None,
        encoder_features=None,
        text_features=None,
        text_mask=None,
    ) -> torch.Tensor:
        emb = self.backbone.get_input_embeddings()(ids)
        emb = emb + self.position_embedding(ids, params, param_mask).to(emb.dtype)
        if pixel_values is not None or encoder_features is not None:
            feats = self.image_features(pixel_values, encoder_features).to(emb.dtype)  # (B, N, D)
            mask = ids == self.image_token_id
            n = int(mask.sum(dim=1).max().item()) if mask.any() else 0
            if n != feats.shape[1] or not torch.all(mask.sum(dim=1) == n):
                raise ValueError(
                    f"{n} image placeholders per sample but the image gives {feats.shape[1]} features"
                )
            emb = emb.masked_scatter(mask[..., None], feats.reshape(-1, feats.shape[-1]))
        if text_features is not None:
            if self.text_projector is None:
                raise ValueError("text features need the sentence encoder (text_encoder=...)")
            mask = ids == self.text_token_id
            if not torch.equal(mask.sum(dim=1), text_mask.sum(dim=1).to(mask.device)):
                raise ValueError(
                    f"{mask.sum(dim=1).tolist()} text placeholders per sample but the "
                    f"sentence encoder gives {text_mask.sum(dim=1).tolist()} states"
                )
            feats = self.text_projector(text_features.to(self.text_projector[0].weight.dtype))
            emb = emb.masked_scatter(mask[..., None], feats[text_mask].to(emb.dtype))
        elif self.text_token_id is not None and bool((ids == self.text_token_id).any()):
            raise ValueError("the prompt has <text> placeholders but no text features were given")
        return emb

    def _backbone(self, embeds, attention_mask, position_ids=None, cache=None, use_cache=False):
        """One backbone call on input embeddings; ``out.cache`` holds the KV cache."""
        kwargs = dict(
            inputs_embeds=embeds,
            attention_mask=attention_mask,
            position_ids=position_ids,
            output_hidden_states=True,
            return_dict=True,
        )
        if use_cache:
            kwargs["cache"] = cache
            kwargs["use_cache"] = True
        else:
            kwargs["use_cache"] = False
        return self.backbone(**kwargs)

    # ------------------------------------------------------------------ training
    def forward(
        self,
        input_ids,
        attention_mask,
        labels,
        params,
        param_mask,
        regress_mask,
        pixel_values=None,
        encoder_features=None,
        text_features=None,
        text_mask=None,
        **_,
    ) -> dict:
        """Teacher-forced loss. Returns ``loss`` and its parts (floats under ``parts``).
        ``text_features`` / ``text_mask``: the sentence encoder's states of each
        row's text (B, T, 384) and which are real (B, T)."""
        embeds = self.embed(
            input_ids,
            params,
            param_mask,
            pixel_values,
            encoder_features=encoder_features,
            text_features=text_features,
            text_mask=text_mask,
        )
        if _right_padded(attention_mask):
            # a causal model's real tokens never see the padding that follows them:
            # no mask, so attention takes its fused causal path (about 15% of a step)
            out = self._backbone(embeds, None)
        else:
            position_ids = (attention_mask.long().cumsum(-1) - 1).clamp(min=0)
            out = self._backbone(embeds, attention_mask, position_ids)
        logits = out.logits[:, :-1].float()
        target = labels[:, 1:]
        ce = F.cross_entropy(
            logits.reshape(-1, logits.shape[-1]), target.reshape(-1), ignore_index=-100
        )
        hidden = out.hidden_states[-1][:, :-1]  # position t predicts token t + 1
        nxt_ids, nxt_params, nxt_mask = input_ids[:, 1:], params[:, 1:].float(), regress_mask[:, 1:]
        parts: dict[str, float] = {"ce": float(ce.detach())}
        reg = hidden.new_zeros((), dtype=torch.float32)
        # the heads run only where a supervised command comes next
        sel = nxt_mask.any(-1)
        h, sel_ids = hidden[sel], nxt_ids[sel]
        sel_params, sel_mask = nxt_params[sel], nxt_mask[sel]
        is_move = sel_ids == self.move_id
        pred_move = self.predict_move(h[is_move])
        pred_edge = self.edge_head(h[~is_move]).float()
        edge_ids, edge_params, edge_mask = (
            sel_ids[~is_move],
            sel_params[~is_move],
            sel_mask[~is_move],
        )
        for cmd in [V.MOVE, *V.EDGE_CHANNELS]:
            if cmd == V.MOVE:
                pred, target, m = pred_move, sel_params[is_move], sel_mask[is_move]
            else:
                where = edge_ids == self.tokenizer.id(cmd)
                pred, target, m = pred_edge[where], edge_params[where], edge_mask[where]
            if not len(pred):
                continue
            width = pred.shape[-1]
            err = ((pred - target[:, :width]) ** 2 * m[:, :width].float()).sum(-1)  # squared L2
            term = err.mean()
            parts[f"l2_{cmd.strip('<>').replace('pattern_cmd_', '')}"] = float(term.detach())
            reg = reg + term
        loss = ce + self.config.regression_weight * reg
        parts["regression"] = float(reg.detach())
        parts["loss"] = float(loss.detach())
        return {"loss": loss, "parts": parts, "logits": out.logits}

    # ------------------------------------------------------------------ generation
    @torch.no_grad()
    def generate(
        self,
        prompts: list,
        max_new_tokens: int = 1024,
        temperature: float = 0.0,
        top_p: float = 1.0,
        constrained: bool = True,
        seed: int | None = None,
        pixel_values=None,
        use_cache: bool = True,
        texts: list[str] | None = None,
        stop_on_repeat: bool = True,
        plans="auto",
        stitch_plans: bool = True,
        feed_forced: bool = True,
        keep: bool = True,
        design: bool = True,
    ) -> list:
        """Patterns for a batch of prompts (``prompts.Example`` values built by
        ``build_prompt``). Greedy when ``temperature`` is 0, else temperature / top-p
        sampling. Left padding; results equal batch-1 ones. ``texts``: each
        prompt's text for the sentence encoder (models with one).
        ``stop_on_repeat``: end a pattern when the model starts a panel whose
        name it has already written (constrained decoding). ``plans``: per prompt
        the (panel name, edge count) list to write, or ``"auto"``: this model's
        planner's where it has one (:mod:`aipparel.model.planner`).
        ``stitch_plans``: with a plan, the stitch tags from this model's stitch
        table (:mod:`aipparel.model.stitches`) where it has one. ``feed_forced``:
        tokens the plan leaves no choice about go in with the token before them
        (same result, about half the steps). ``keep``: an edit's panels that this
        model's edit keeper (:mod:`aipparel.model.keeper`) keeps are copied from
        the source. ``design``: a garment made from nothing (no edit) is the one
        this model's garment designer (:mod:`aipparel.model.designer`) builds,
        where it has one and the design builds into a valid pattern; the decoder
        writes the others."""
        from aipparel.model.generation import generate

        return generate(
            self,
            prompts,
            max_new_tokens,
            temperature,
            top_p,
            constrained,
            seed,
            pixel_values,
            use_cache,
            texts,
            stop_on_repeat,
            plans,
            stitch_plans,
            feed_forced,
            keep,
            design,
        )

    # ------------------------------------------------------------------ save / load
    def _own_parts(self) -> tuple[str, ...]:
        """The modules this class adds to the backbone and saves itself (the frozen
        PyPI encoder is not among them: it comes with its package)."""
        parts = ("edge_head", "move_head", "edge_embed", "move_embed")
        parts += ("projector",) if self.projector is not None else ()
        return parts + (("text_projector",) if self.text_projector is not None else ())

    def heads_state(self) -> dict[str, torch.Tensor]:
        out = {}
        for name in self._own_parts():
            for k, v in getattr(self, name).state_dict().items():
                out[f"{name}.{k}"] = v.detach().contiguous()
        return out

    def save_pretrained(self, path: str | os.PathLike) -> Path:
        """Backbone (safetensors), heads (safetensors), config, text tokenizer, statistics."""
        from safetensors.torch import save_file

        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        self.backbone.save_pretrained(path / "backbone", safe_serialization=True)
        self.tokenizer.text.save_pretrained(path / "tokenizer")
        self.tokenizer.stats.save(path / "stats.json")
        if self.tokenizer.starts is not None:
            self.tokenizer.starts.save(path)
        elif (path / STARTS_FILE).exists():
            (path / STARTS_FILE).unlink()
        save_file(self.heads_state(), str(path / HEADS_NAME))
        if getattr(self, "planner", None) is not None:
            self.planner.save(path)
        if getattr(self, "stitch_table", None) is not None:
            self.stitch_table.save(path)
        if getattr(self, "keeper", None) is not None:
            self.keeper.save(path)
        for part in ("designer", "design_reader", "design_editor", "picture_reader"):
            if getattr(self, part, None) is not None:
                getattr(self, part).save(path)
        cfg = asdict(self.config)
        cfg["stitch_seed"] = self.tokenizer.stitch_seed
        (path / CONFIG_NAME).write_text(json.dumps(cfg, indent=2) + "\n")
        return path

    @classmethod
    def from_pretrained(
        cls, path: str | os.PathLike, torch_dtype=None, defer_backbone: bool = False
    ) -> AIpparelModel:
        """``defer_backbone``: a causal-LM backbone is read when first used
        (:class:`DeferredBackbone`), not here; for inference, where the garment
        designer answers most prompts without it. Training needs it loaded (its
        parameters are not among the model's until then)."""
        from safetensors.torch import load_file

        from aipparel.tokenizer.commands import PatternTokenizer
        from aipparel.tokenizer.starts import LoopStarts
        from aipparel.tokenizer.stats import NormStats
        from aipparel.tokenizer.text import read_text_tokenizer

        path = Path(path)
        if not (path / CONFIG_NAME).exists():
            raise FileNotFoundError(f"{path}: no {CONFIG_NAME} (not a saved AIpparel model)")
        cfg = AIpparelConfig(**json.loads((path / CONFIG_NAME).read_text()))
        tok = PatternTokenizer(
            read_text_tokenizer(path / "tokenizer"),
            NormStats.load(path / "stats.json"),
            cfg.stitch_seed,
            LoopStarts.load(path),
        )
        if defer_backbone and cfg.backbone_class != "LlavaForConditionalGeneration":
            backbone = DeferredBackbone(path / "backbone", torch_dtype)
        else:
            backbone = _load_backbone(path / "backbone", cfg.backbone_class, torch_dtype)
        model = cls(backbone, tok, cfg, init_new_tokens=False)
        state = load_file(str(path / HEADS_NAME))
        for name in model._own_parts():
            part = {k[len(name) + 1 :]: v for k, v in state.items() if k.startswith(name + ".")}
            getattr(model, name).load_state_dict(part)
        from aipparel.model.planner import Planner

        planner = Planner.load(path)
        if planner is not None:
            planner.requires_grad_(False)
            model.planner = planner
        from aipparel.model.stitches import StitchTable

        model.stitch_table = StitchTable.load(path)
        from aipparel.model.keeper import Keeper

        keeper = Keeper.load(path)
        if keeper is not None:
            keeper.requires_grad_(False)
            model.keeper = keeper
        from aipparel.model.designer import DesignEditor, Designer, DesignReader
        from aipparel.model.picture_reader import PictureReader

        for part, cls in (
            ("designer", Designer),
            ("design_reader", DesignReader),
            ("design_editor", DesignEditor),
            ("picture_reader", PictureReader),
        ):
            net = cls.load(path)
            if net is not None:
                net.requires_grad_(False)
                setattr(model, part, net)
        model.eval()
        return model


def _load_backbone(folder: Path, backbone_class: str, dtype):
    from transformers.utils import logging as hf_logging

    if backbone_class == "LlavaForConditionalGeneration":
        from transformers import LlavaForConditionalGeneration as Loader
    else:
        from transformers import AutoModelForCausalLM as Loader  # noqa: N813
    bars = hf_logging.is_progress_bar_enabled()
    hf_logging.disable_progress_bar()  # "Loading weights" for a local folder says nothing
    try:
        return Loader.from_pretrained(str(folder), local_files_only=True, dtype=dtype)
    finally:
        if bars:
            hf_logging.enable_progress_bar()


def small_llama(
    tokenizer,
    hidden: int = 256,
    layers: int = 4,
    heads: int = 4,
    max_positions: int = 2048,
    seed: int = 0,
    intermediate: int | None = None,
):
    """A Llama built from a config (no download), sized for these CPUs; the MLP
    width defaults to Llama's 8/3 of ``hidden`` (rounded down to a multiple of 8)."""
    from transformers import LlamaConfig, LlamaForCausalLM

    torch.manual_seed(seed)
    text = tokenizer.text
    config = LlamaConfig(
        vocab_size=len(text),
        hidden_size=hidden,
        intermediate_size=intermediate or hidden * 4 * 2 // 3 // 8 * 8 or 8,
        num_hidden_layers=layers,
        num_attention_heads=heads,
        num_key_value_heads=heads,
        max_position_embeddings=max_positions,
        bos_token_id=text.bos_token_id,
        eos_token_id=text.eos_token_id,
        pad_token_id=text.pad_token_id,
        tie_word_embeddings=False,
    )
    return LlamaForCausalLM(config)


def build_model(tokenizer, backbone=None, **small) -> AIpparelModel:
    """An AIpparel model on ``backbone`` (default: :func:`small_llama`)."""
    backbone = backbone if backbone is not None else small_llama(tokenizer, **small)
    return AIpparelModel(backbone, tokenizer)
