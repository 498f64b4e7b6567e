"""Pieces shared by the inpainting architectures: the PatchGAN discriminator, the input layout,
the optional VGG-19 perceptual network, and the losses."""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F


def pad_to_multiple(x, m: int):
    """``x`` padded (replicate, bottom and right) to a multiple of ``m`` on both sides, and a
    function cropping a result of the padded size back to ``x``'s."""
    size = x.shape[-2:]
    pad = [(-s) % m for s in size]
    if any(pad):
        x = F.pad(x, (0, pad[1], 0, pad[0]), mode="replicate")
    return x, lambda y: y[..., : size[0], : size[1]]


def net_input(image, mask):
    """``[image * (1 - mask), mask]``: the masked curvature image and its hole mask (B,4,H,W)."""
    return torch.cat([image * (1.0 - mask), mask], dim=1)


class PatchDiscriminator(nn.Module):
    """PatchGAN (Isola et al. 2017; LaMa's ``NLayerDiscriminator``): strided 4x4 convolutions,
    one logit per receptive-field patch. Returns ``(logits, features)``, the features feeding the
    feature-matching loss. ``spectral`` wraps every convolution in spectral normalization (as
    AOT-GAN's discriminator does) instead of using batch normalization."""

    def __init__(self, in_ch: int = 3, ndf: int = 64, n_layers: int = 3, spectral: bool = False):
        super().__init__()
        sn = nn.utils.spectral_norm if spectral else (lambda m: m)
        norm = (lambda c: nn.Identity()) if spectral else nn.BatchNorm2d
        layers = [nn.Sequential(sn(nn.Conv2d(in_ch, ndf, 4, 2, 1)), nn.LeakyReLU(0.2, True))]
        ch = ndf
        for i in range(1, n_layers + 1):
            nxt = min(ndf * 2 ** i, ndf * 8)
            stride = 2 if i < n_layers else 1
            layers.append(nn.Sequential(sn(nn.Conv2d(ch, nxt, 4, stride, 1)), norm(nxt),
                                        nn.LeakyReLU(0.2, True)))
            ch = nxt
        self.body = nn.ModuleList(layers)
        self.head = nn.Conv2d(ch, 1, 4, 1, 1)

    def forward(self, x):
        feats = []
        for layer in self.body:
            x = layer(x)
            feats.append(x)
        return self.head(x), feats


def down_mask(mask, size):
    """The hole mask at the discriminator's output resolution (area average)."""
    return F.interpolate(mask, size=size, mode="area")


def masked_l1(pred, target, mask, valid, *, hole: float, known: float):
    """L1 over the patch, weighted ``hole`` in the hole and ``known`` elsewhere inside it."""
    w = valid * (hole * mask + known * (1.0 - mask))
    return (w * (pred - target).abs()).sum() / (w.sum() * pred.shape[1]).clamp_min(1.0)


def laplace_nll(pred, log_b, target, mask, valid):
    """The Laplace negative log-likelihood ``|y - mu| / b + log b`` of the truth ``target`` about
    the prediction ``pred`` (``mu``, detached: this trains the scale alone) with scale ``b =
    exp(log_b)``, averaged over the hole's pixels inside the patch (``(B,1,H,W)`` each).

    Minimized per pixel at ``b = |y - mu|``: a calibrated scale is the expected absolute error."""
    w = valid * mask
    err = (pred.detach() - target).abs()
    return (w * (err * torch.exp(-log_b) + log_b)).sum() / w.sum().clamp_min(1.0)


def feature_matching(fake_feats, real_feats):
    return sum(F.l1_loss(f, r.detach()) for f, r in zip(fake_feats, real_feats)) / len(fake_feats)


def r1_penalty(real_logits, real):
    (grad,) = torch.autograd.grad(real_logits.sum(), real, create_graph=True)
    return grad.pow(2).reshape(grad.shape[0], -1).sum(1).mean()


# VGG-19 ``features`` in torchvision's layout, so that a torchvision state dict
# (``vgg19-dcbb9e9d.pth``, keys ``features.N.weight``) loads with strict keys.
_VGG19 = [64, 64, "M", 128, 128, "M", 256, 256, 256, 256, "M", 512, 512, 512, 512, "M",
          512, 512, 512, 512, "M"]
_PERCEPTUAL_LAYERS = (3, 8, 17, 26, 35)                   # relu1_2 ... relu5_4


class VGGPerceptual(nn.Module):
    """Perceptual loss on VGG-19 activations (ImageNet normalization), weights from a file the
    user supplies (``train.perceptual_weights``); nothing is downloaded."""

    def __init__(self, path):
        super().__init__()
        layers, ch = [], 3
        for v in _VGG19:
            if v == "M":
                layers.append(nn.MaxPool2d(2, 2))
            else:
                layers += [nn.Conv2d(ch, v, 3, padding=1), nn.ReLU(inplace=False)]
                ch = v
        self.features = nn.Sequential(*layers)
        state = torch.load(path, map_location="cpu", weights_only=True)
        state = {k[len("features."):]: v for k, v in state.items() if k.startswith("features.")}
        self.features.load_state_dict(state, strict=True)
        self.requires_grad_(False).eval()
        self.register_buffer("mean", torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1))
        self.register_buffer("std", torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1))

    def forward(self, pred, target):
        x, y = (pred - self.mean) / self.std, (target - self.mean) / self.std
        loss = 0.0
        for i, layer in enumerate(self.features):
            x, y = layer(x), layer(y)
            if i in _PERCEPTUAL_LAYERS:
                loss = loss + F.l1_loss(x, y)
            if i >= _PERCEPTUAL_LAYERS[-1]:
                break
        return loss / len(_PERCEPTUAL_LAYERS)
