"""Writes a YOLOv5n-sized network (the v6 architecture at width 0.25, depth 0.33, random weights) as an
ONNX file with the road classes and the YOLOv5 output layout, for timing beside our model:

    python benchmarks/yolov5n_like.py /tmp/yolov5n_like.onnx [--height 256 --width 320]
    python benchmarks/detector.py --other /tmp/yolov5n_like.onnx

Needs the ``train`` extra (PyTorch, onnx). The weights are random: only its speed means anything.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import onnx
import torch
from torch import nn

from roverbt.common.road_classes import ROAD_CLASSES

ANCHORS = ((10, 13, 16, 30, 33, 23), (30, 61, 62, 45, 59, 119), (116, 90, 156, 198, 373, 326))
STRIDES = (8, 16, 32)


class Conv(nn.Sequential):
    def __init__(self, c1: int, c2: int, k: int = 1, s: int = 1, p: int | None = None) -> None:
        super().__init__(nn.Conv2d(c1, c2, k, s, k // 2 if p is None else p, bias=False), nn.BatchNorm2d(c2), nn.SiLU())


class Bottleneck(nn.Module):
    def __init__(self, c: int, shortcut: bool) -> None:
        super().__init__()
        self.cv1, self.cv2, self.add = Conv(c, c, 1), Conv(c, c, 3), shortcut

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.cv2(self.cv1(x))
        return x + y if self.add else y


class C3(nn.Module):
    def __init__(self, c1: int, c2: int, n: int = 1, shortcut: bool = True) -> None:
        super().__init__()
        c = c2 // 2
        self.cv1, self.cv2, self.cv3 = Conv(c1, c, 1), Conv(c1, c, 1), Conv(2 * c, c2, 1)
        self.m = nn.Sequential(*(Bottleneck(c, shortcut) for _ in range(n)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.cv3(torch.cat([self.m(self.cv1(x)), self.cv2(x)], 1))


class SPPF(nn.Module):
    def __init__(self, c1: int, c2: int) -> None:
        super().__init__()
        self.cv1, self.cv2 = Conv(c1, c1 // 2, 1), Conv(c1 // 2 * 4, c2, 1)
        self.pool = nn.MaxPool2d(5, 1, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.cv1(x)
        y1 = self.pool(x)
        y2 = self.pool(y1)
        return self.cv2(torch.cat([x, y1, y2, self.pool(y2)], 1))


class YoloV5n(nn.Module):
    def __init__(self, classes: int) -> None:
        super().__init__()
        self.no = 5 + classes
        self.b1 = nn.Sequential(Conv(3, 16, 6, 2, 2), Conv(16, 32, 3, 2), C3(32, 32, 1), Conv(32, 64, 3, 2),
                                C3(64, 64, 2))
        self.b2 = nn.Sequential(Conv(64, 128, 3, 2), C3(128, 128, 3))
        self.b3 = nn.Sequential(Conv(128, 256, 3, 2), C3(256, 256, 1), SPPF(256, 256))
        self.h1, self.h2 = Conv(256, 128, 1), C3(256, 128, 1, False)
        self.h3, self.h4 = Conv(128, 64, 1), C3(128, 64, 1, False)
        self.h5, self.h6 = Conv(64, 64, 3, 2), C3(128, 128, 1, False)
        self.h7, self.h8 = Conv(128, 128, 3, 2), C3(256, 256, 1, False)
        self.detect = nn.ModuleList(nn.Conv2d(c, 3 * self.no, 1) for c in (64, 128, 256))
        self.up = nn.Upsample(scale_factor=2, mode="nearest")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p3 = self.b1(x)
        p4 = self.b2(p3)
        p5 = self.b3(p4)
        t5 = self.h1(p5)
        t4 = self.h3(self.h2(torch.cat([self.up(t5), p4], 1)))
        o3 = self.h4(torch.cat([self.up(t4), p3], 1))
        o4 = self.h6(torch.cat([self.h5(o3), t4], 1))
        o5 = self.h8(torch.cat([self.h7(o4), t5], 1))
        outs = []
        for feat, conv, stride, anchors in zip((o3, o4, o5), self.detect, STRIDES, ANCHORS, strict=True):
            b, _, h, w = feat.shape
            y = conv(feat).view(b, 3, self.no, h, w).permute(0, 1, 3, 4, 2).sigmoid()
            gy, gx = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32),
                                    indexing="ij")
            grid = torch.stack([gx, gy], -1).view(1, 1, h, w, 2)
            anchor = torch.tensor(anchors, dtype=torch.float32).view(1, 3, 1, 1, 2)
            xy = (y[..., :2] * 2 - 0.5 + grid) * stride
            wh = (y[..., 2:4] * 2) ** 2 * anchor
            outs.append(torch.cat([xy, wh, y[..., 4:]], -1).view(b, -1, self.no))
        return torch.cat(outs, 1)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--height", type=int, default=256)
    parser.add_argument("--width", type=int, default=320)
    args = parser.parse_args()
    net = YoloV5n(len(ROAD_CLASSES)).eval()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(net, torch.zeros(1, 3, args.height, args.width), str(args.out), dynamo=False,
                          opset_version=17, input_names=["images"], output_names=["output0"])
    model = onnx.load(str(args.out))
    entry = model.metadata_props.add()
    entry.key, entry.value = "names", str(dict(enumerate(ROAD_CLASSES)))
    onnx.save(model, str(args.out))
    params = sum(p.numel() for p in net.parameters())
    print(f"wrote {args.out}: YOLOv5n-sized, {params / 1e6:.2f} M parameters, input {args.height}x{args.width}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
