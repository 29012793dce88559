"""Upstream checkpoint layouts, written down from each project's own code (not from our loader).

Shapes are templates over: ``D`` embed dim, ``L`` depth, ``P`` patch, ``N`` patch tokens,
``Dd``/``Ld`` MAE decoder dim/depth, ``H`` R3M language-head hidden size, ``E`` R3M visual feature
dim, ``T`` text feature dim (DistilBERT: 768). ``{i}`` ranges over encoder blocks, ``{j}`` over
decoder blocks.

Sources:
* MAE -- facebookresearch/mae @ be47fef7a727943547afb0c670cf1b26034c3c89, ``util/misc.py::save_model``
  (``{'model', 'optimizer', 'epoch', 'scaler', 'args'}``, ``args`` an ``argparse.Namespace``) and
  ``models_mae.py::MaskedAutoencoderViT`` @ 6a2ba402291005b003a70e99f7c87d1a2c376b0d (encoder:
  ``cls_token, pos_embed, patch_embed, blocks, norm``; decoder: ``mask_token, decoder_embed,
  decoder_pos_embed, decoder_blocks, decoder_norm, decoder_pred``); the released
  ``mae_pretrain_vit_base.pth`` holds ``{'model': encoder}``.
* MVP -- ir413/mvp @ 27cd7b376c1ade6444ce71d840a7819db73e8b7d, ``mvp/backbones/vit.py``:
  ``torch.load(f)['model']`` into timm's VisionTransformer with the head deleted.
* VC-1 -- facebookresearch/eai-vc @ 17a27aeae31bf1088daf686d73faab7e43f78f41,
  ``vc_models/models/vit/vit.py::load_mae_encoder``: ``torch.load(path)['model']``, keys containing
  ``decoder`` or ``mask_token`` filtered out (an MAE pre-training state dict).
* R3M -- facebookresearch/r3m @ 0cc9ca916fa8e87ae9a69e2edc665148839fb0c0,
  ``r3m/train_representation.py::save_snapshot`` (``{'r3m': DataParallel(R3M).state_dict()}``, plus
  ``global_step`` in ``snapshot.pt``); ``r3m/models/models_r3m.py`` @ 862c04f9: ``convnet`` =
  torchvision ResNet with ``fc = Identity`` or, for ``size == 0``, a Hugging Face ``ViTModel``;
  ``lang_enc`` (DistilBERT under ``lang_enc.model``) and ``lang_rew.pred`` (5 Linear layers,
  ``models_language.py``); ``r3m/__init__.py::remove_language_head`` drops both.
"""

from __future__ import annotations

VIT_ENCODER = {
    "cls_token": ("1", "1", "D"),
    "pos_embed": ("1", "N+1", "D"),
    "patch_embed.proj.weight": ("D", "3", "P", "P"),
    "patch_embed.proj.bias": ("D",),
    "blocks.{i}.norm1.weight": ("D",),
    "blocks.{i}.norm1.bias": ("D",),
    "blocks.{i}.attn.qkv.weight": ("3*D", "D"),
    "blocks.{i}.attn.qkv.bias": ("3*D",),
    "blocks.{i}.attn.proj.weight": ("D", "D"),
    "blocks.{i}.attn.proj.bias": ("D",),
    "blocks.{i}.norm2.weight": ("D",),
    "blocks.{i}.norm2.bias": ("D",),
    "blocks.{i}.mlp.fc1.weight": ("4*D", "D"),
    "blocks.{i}.mlp.fc1.bias": ("4*D",),
    "blocks.{i}.mlp.fc2.weight": ("D", "4*D"),
    "blocks.{i}.mlp.fc2.bias": ("D",),
    "norm.weight": ("D",),
    "norm.bias": ("D",),
}

MAE_DECODER = {
    "mask_token": ("1", "1", "Dd"),
    "decoder_embed.weight": ("Dd", "D"),
    "decoder_embed.bias": ("Dd",),
    "decoder_pos_embed": ("1", "N+1", "Dd"),
    "decoder_blocks.{j}.norm1.weight": ("Dd",),
    "decoder_blocks.{j}.norm1.bias": ("Dd",),
    "decoder_blocks.{j}.attn.qkv.weight": ("3*Dd", "Dd"),
    "decoder_blocks.{j}.attn.qkv.bias": ("3*Dd",),
    "decoder_blocks.{j}.attn.proj.weight": ("Dd", "Dd"),
    "decoder_blocks.{j}.attn.proj.bias": ("Dd",),
    "decoder_blocks.{j}.norm2.weight": ("Dd",),
    "decoder_blocks.{j}.norm2.bias": ("Dd",),
    "decoder_blocks.{j}.mlp.fc1.weight": ("4*Dd", "Dd"),
    "decoder_blocks.{j}.mlp.fc1.bias": ("4*Dd",),
    "decoder_blocks.{j}.mlp.fc2.weight": ("Dd", "4*Dd"),
    "decoder_blocks.{j}.mlp.fc2.bias": ("Dd",),
    "decoder_norm.weight": ("Dd",),
    "decoder_norm.bias": ("Dd",),
    "decoder_pred.weight": ("P*P*3", "Dd"),
    "decoder_pred.bias": ("P*P*3",),
}

# Hugging Face ViTModel (transformers/models/vit/modeling_vit.py), as R3M's size-0 convnet.
HF_VIT = {
    "embeddings.cls_token": ("1", "1", "D"),
    "embeddings.position_embeddings": ("1", "N+1", "D"),
    "embeddings.patch_embeddings.projection.weight": ("D", "3", "P", "P"),
    "embeddings.patch_embeddings.projection.bias": ("D",),
    "encoder.layer.{i}.attention.attention.query.weight": ("D", "D"),
    "encoder.layer.{i}.attention.attention.query.bias": ("D",),
    "encoder.layer.{i}.attention.attention.key.weight": ("D", "D"),
    "encoder.layer.{i}.attention.attention.key.bias": ("D",),
    "encoder.layer.{i}.attention.attention.value.weight": ("D", "D"),
    "encoder.layer.{i}.attention.attention.value.bias": ("D",),
    "encoder.layer.{i}.attention.output.dense.weight": ("D", "D"),
    "encoder.layer.{i}.attention.output.dense.bias": ("D",),
    "encoder.layer.{i}.intermediate.dense.weight": ("4*D", "D"),
    "encoder.layer.{i}.intermediate.dense.bias": ("4*D",),
    "encoder.layer.{i}.output.dense.weight": ("D", "4*D"),
    "encoder.layer.{i}.output.dense.bias": ("D",),
    "encoder.layer.{i}.layernorm_before.weight": ("D",),
    "encoder.layer.{i}.layernorm_before.bias": ("D",),
    "encoder.layer.{i}.layernorm_after.weight": ("D",),
    "encoder.layer.{i}.layernorm_after.bias": ("D",),
    "layernorm.weight": ("D",),
    "layernorm.bias": ("D",),
    "pooler.dense.weight": ("D", "D"),
    "pooler.dense.bias": ("D",),
}

# R3M's language reward head (models_language.py::LanguageReward.pred) and a slice of the DistilBERT
# sentence encoder it keeps under lang_enc.model (transformers DistilBertModel names).
R3M_LANG = {
    "lang_rew.pred.0.weight": ("H", "2*E+T"),
    "lang_rew.pred.0.bias": ("H",),
    "lang_rew.pred.2.weight": ("H", "H"),
    "lang_rew.pred.2.bias": ("H",),
    "lang_rew.pred.4.weight": ("H", "H"),
    "lang_rew.pred.4.bias": ("H",),
    "lang_rew.pred.6.weight": ("H", "H"),
    "lang_rew.pred.6.bias": ("H",),
    "lang_rew.pred.8.weight": ("1", "H"),
    "lang_rew.pred.8.bias": ("1",),
    "lang_enc.model.embeddings.word_embeddings.weight": ("64", "T"),
    "lang_enc.model.embeddings.position_embeddings.weight": ("16", "T"),
    "lang_enc.model.embeddings.LayerNorm.weight": ("T",),
    "lang_enc.model.embeddings.LayerNorm.bias": ("T",),
    "lang_enc.model.transformer.layer.0.attention.q_lin.weight": ("T", "T"),
    "lang_enc.model.transformer.layer.0.attention.q_lin.bias": ("T",),
}

LAYOUTS = {
    "mae-pretrain": {"top": ("model", "optimizer", "epoch", "scaler", "args"), "model": (VIT_ENCODER, MAE_DECODER)},
    "mae-encoder": {"top": ("model",), "model": (VIT_ENCODER,)},
    "mvp": {"top": ("model",), "model": (VIT_ENCODER,)},
    "vc1": {"top": ("model",), "model": (VIT_ENCODER, MAE_DECODER)},
    "r3m-resnet": {"top": ("r3m",), "prefix": "module.", "convnet": "torchvision", "lang": R3M_LANG},
    "r3m-snapshot-resnet": {"top": ("r3m", "global_step"), "prefix": "module.", "convnet": "torchvision",
                            "lang": R3M_LANG},
    "r3m-vit": {"top": ("r3m",), "prefix": "module.", "convnet": HF_VIT, "lang": R3M_LANG},
}


def expand(template: dict[str, tuple[str, ...]], dims: dict[str, int]) -> dict[str, tuple[int, ...]]:
    """Concrete ``name -> shape`` for one template at the sizes in ``dims``."""
    out = {}
    for name, shape in template.items():
        blocks = range(dims["L"]) if "{i}" in name else range(dims["Ld"]) if "{j}" in name else [None]
        for k in blocks:
            key = name.format(i=k, j=k) if k is not None else name
            out[key] = tuple(int(eval(s, {}, dict(dims))) for s in shape)
    return out
