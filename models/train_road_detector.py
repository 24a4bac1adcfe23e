"""Trains roverbt's road-object detector on a YOLO-layout dataset and exports it to ONNX.

The network is a small anchor-free single-scale detector (stride 8, features from stride 16 fused
in), trainable on a 2-core CPU. The exported graph decodes its own output into the YOLOv5 layout
``[1, N, 5 + classes]`` (cx, cy, w, h in input pixels, objectness, class scores), and carries its
class names in the model metadata (``names``, as Ultralytics exporters write it), so the runtime
decoder serves it exactly like a user's YOLOv5 export.

Needs the ``train`` extra (``pip install -e ".[train]"``)::

    roverbt dataset data/road --train 10000 --val 1000 --test 1000
    python models/train_road_detector.py --data data/road --epochs 12 --out models/road_detector.onnx

Fine-tune on your own photos (YOLO layout, same class names) from the shipped weights with
``--init models/road_detector.pt``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

import cv2
import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 - the usual alias
from torch import nn

from roverbt.common.road_classes import ROAD_CLASSES
from roverbt.perception.letterbox import letterbox
from roverbt.perception.yolo_dataset import DatasetError, iter_split, read_names

INPUT_SIZE = (256, 320)  # (height, width): a 640 x 480 frame at half size, padded 8 px top and bottom
STRIDE = 8
WIDTHS = (16, 24, 48, 64)
CENTRE_RADIUS = 1.5  # cells within this many strides of a box centre (and inside the box) learn that box
BOX_WEIGHT = 5.0


def conv_bn_relu(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, dilation, dilation=dilation, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class RoadDetectorNet(nn.Module):
    """Backbone to stride 16, fused back to stride 8; one head: 4 box distances, objectness, classes."""

    def __init__(self, classes: int, widths: tuple[int, int, int, int] = WIDTHS) -> None:
        super().__init__()
        a, b, c, d = widths
        self.to_stride4 = nn.Sequential(conv_bn_relu(3, a, 2), conv_bn_relu(a, b, 2), conv_bn_relu(b, b))
        self.to_stride8 = nn.Sequential(conv_bn_relu(b, c, 2), conv_bn_relu(c, c))
        self.to_stride16 = nn.Sequential(conv_bn_relu(c, d, 2), conv_bn_relu(d, d), conv_bn_relu(d, d, dilation=2))
        self.fuse = nn.Sequential(nn.Conv2d(c + d, c, 1, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True),
                                  conv_bn_relu(c, c))
        self.head = nn.Conv2d(c, 5 + classes, 1)
        with torch.no_grad():
            self.head.bias[4:] = -4.6  # start near p = 0.01 for objectness and classes: stable early training

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) floats in 0..1 -> raw (B, 5 + C, H / 8, W / 8)."""
        f8 = self.to_stride8(self.to_stride4(x))
        f16 = self.to_stride16(f8)
        return self.head(self.fuse(torch.cat([f8, F.interpolate(f16, scale_factor=2.0, mode="nearest")], 1)))


def cell_centres(h: int, w: int) -> tuple[torch.Tensor, torch.Tensor]:
    ys, xs = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32), indexing="ij")
    return (xs + 0.5) * STRIDE, (ys + 0.5) * STRIDE


def decode_boxes(raw: torch.Tensor) -> torch.Tensor:
    """Raw (B, 5 + C, H, W) -> boxes (B, H, W, 4) as x1 y1 x2 y2 in input pixels."""
    _, _, h, w = raw.shape
    gx, gy = cell_centres(h, w)
    dist = torch.exp(raw[:, :4].clamp(max=7.0)) * STRIDE
    return torch.stack([gx - dist[:, 0], gy - dist[:, 1], gx + dist[:, 2], gy + dist[:, 3]], dim=-1)


class YoloV5Output(nn.Module):
    """Wraps the network for export: letterboxed RGB in 0..1 -> (1, N, 5 + C) in the YOLOv5 layout."""

    def __init__(self, net: RoadDetectorNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        raw = self.net(x)
        box = decode_boxes(raw)
        xywh = torch.cat([(box[..., :2] + box[..., 2:]) / 2, box[..., 2:] - box[..., :2]], dim=-1)
        scores = torch.sigmoid(raw[:, 4:]).permute(0, 2, 3, 1)
        out = torch.cat([xywh, scores], dim=-1)
        return out.reshape(out.shape[0], -1, out.shape[-1])


def assign_targets(boxes: list[np.ndarray], h: int, w: int, classes: int) -> tuple[np.ndarray, ...]:
    """Which cell learns which box.

    Args:
        boxes: per image, (K, 5) rows of class x1 y1 x2 y2 in input pixels.

    Returns:
        (positive mask (B, H, W), target boxes (B, H, W, 4), target classes (B, H, W)).
    """
    b = len(boxes)
    positive = np.zeros((b, h, w), bool)
    target = np.zeros((b, h, w, 4), np.float32)
    cls = np.zeros((b, h, w), np.int64)
    area = np.full((b, h, w), np.inf, np.float32)
    gx = (np.arange(w) + 0.5) * STRIDE
    gy = (np.arange(h) + 0.5) * STRIDE
    r = CENTRE_RADIUS * STRIDE
    for i, rows in enumerate(boxes):
        for c, x1, y1, x2, y2 in rows:
            cx, cy = (x1 + x2) / 2, (y1 + y2) / 2
            inx = (gx > x1) & (gx < x2) & (np.abs(gx - cx) <= r)
            iny = (gy > y1) & (gy < y2) & (np.abs(gy - cy) <= r)
            cells = iny[:, None] & inx[None, :]
            # A box smaller than a cell still gets the cell holding its centre.
            cells[min(h - 1, int(cy // STRIDE)), min(w - 1, int(cx // STRIDE))] = True
            a = (x2 - x1) * (y2 - y1)
            take = cells & (a < area[i])
            area[i][take] = a
            positive[i][take] = True
            target[i][take] = (x1, y1, x2, y2)
            cls[i][take] = int(c)
    return positive, target, cls


def giou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Generalised IoU of paired x1 y1 x2 y2 boxes (N, 4)."""
    lt, rb = torch.max(a[:, :2], b[:, :2]), torch.min(a[:, 2:], b[:, 2:])
    inter = (rb - lt).clamp(min=0).prod(1)
    union = (a[:, 2:] - a[:, :2]).prod(1) + (b[:, 2:] - b[:, :2]).prod(1) - inter
    iou = inter / union.clamp(min=1e-6)
    hull = (torch.max(a[:, 2:], b[:, 2:]) - torch.min(a[:, :2], b[:, :2])).prod(1)
    return iou - (hull - union) / hull.clamp(min=1e-6)


def detection_loss(raw: torch.Tensor, boxes: list[np.ndarray], classes: int) -> tuple[torch.Tensor, dict]:
    """YOLOX-style loss: objectness BCE over all cells, class BCE and GIoU on assigned cells, per positive."""
    b, _, h, w = raw.shape
    positive, target, cls = (torch.from_numpy(t) for t in assign_targets(boxes, h, w, classes))
    npos = max(1, int(positive.sum()))
    obj_loss = F.binary_cross_entropy_with_logits(raw[:, 4], positive.float(), reduction="sum") / npos
    if positive.any():
        pred = decode_boxes(raw)[positive]
        box_loss = (1.0 - giou(pred, target[positive])).sum() / npos
        logits = raw[:, 5:].permute(0, 2, 3, 1)[positive]
        cls_loss = F.binary_cross_entropy_with_logits(logits, F.one_hot(cls[positive], classes).float(),
                                                      reduction="sum") / npos
    else:
        box_loss = cls_loss = raw.sum() * 0.0
    total = BOX_WEIGHT * box_loss + obj_loss + cls_loss
    return total, {"box": box_loss.item(), "obj": obj_loss.item(), "cls": cls_loss.item()}


def load_split(root: Path, split: str, classes: int, limit: int | None = None) -> tuple[torch.Tensor, list]:
    """Letterboxed images (N, H, W, 3) uint8 and per-image boxes (K, 5: class x1 y1 x2 y2) in input pixels."""
    images, boxes = [], []
    for n, (path, rows) in enumerate(iter_split(root, split, classes)):
        if limit is not None and n >= limit:
            break
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise DatasetError(f"{path}: not a readable image")
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        h, w = rgb.shape[:2]
        img, place = letterbox(rgb, INPUT_SIZE)
        xyxy = np.column_stack([(rows[:, 1] - rows[:, 3] / 2) * w, (rows[:, 2] - rows[:, 4] / 2) * h,
                                (rows[:, 1] + rows[:, 3] / 2) * w, (rows[:, 2] + rows[:, 4] / 2) * h])
        images.append(img)
        boxes.append(np.column_stack([rows[:, :1], place.to_input(xyxy.reshape(-1, 4))]).astype(np.float32))
    if not images:
        raise DatasetError(f"{root / 'images' / split}: no images")
    return torch.from_numpy(np.stack(images)), boxes


def to_input(batch: torch.Tensor) -> torch.Tensor:
    return batch.permute(0, 3, 1, 2).float().div_(255.0)


def evaluate_loss(net: nn.Module, images: torch.Tensor, boxes: list, classes: int, batch: int) -> float:
    net.eval()
    total = 0.0
    with torch.no_grad():
        for i in range(0, len(images), batch):
            loss, _ = detection_loss(net(to_input(images[i:i + batch])), boxes[i:i + batch], classes)
            total += float(loss) * len(boxes[i:i + batch])
    net.train()
    return total / len(images)


def export_onnx(net: RoadDetectorNet, names: tuple[str, ...], path: Path, notes: dict) -> None:
    """Writes the YOLOv5-layout ONNX graph with ``names``, ``imgsz`` and ``stride`` in its metadata."""
    import onnx

    net.eval()
    wrapped = YoloV5Output(net)
    dummy = torch.zeros(1, 3, *INPUT_SIZE)
    path.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():  # the TorchScript exporter announces its own deprecation
        warnings.simplefilter("ignore")
        torch.onnx.export(wrapped, dummy, str(path), dynamo=False, opset_version=17, input_names=["images"],
                          output_names=["output0"], do_constant_folding=True)
    model = onnx.load(str(path))
    meta = {"names": str(dict(enumerate(names))), "imgsz": str(list(INPUT_SIZE)), "stride": str(STRIDE),
            "description": "roverbt road-object detector (YOLOv5 output layout)", **notes}
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, str(value)
    onnx.save(model, str(path))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, required=True, help="dataset folder in the YOLO layout (with data.yaml)")
    parser.add_argument("--out", type=Path, default=Path("models/road_detector.onnx"), help="ONNX file to write")
    parser.add_argument("--epochs", type=int, default=12)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--lr", type=float, default=3e-3)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--limit", type=int, default=None, help="use at most this many training images")
    parser.add_argument("--init", type=Path, default=None, help="start from these weights (.pt) to fine-tune")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    try:
        names = read_names(args.data)
        if tuple(names) != ROAD_CLASSES:
            print(f"note: {args.data / 'data.yaml'} names {list(names)}; roverbt's trees expect {list(ROAD_CLASSES)}",
                  file=sys.stderr)
        images, boxes = load_split(args.data, "train", len(names), args.limit)
        val = load_split(args.data, "val", len(names), None if args.limit is None else max(8, args.limit // 8)) \
            if (args.data / "images" / "val").is_dir() else None
    except DatasetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    net = RoadDetectorNet(len(names))
    if args.init is not None:
        net.load_state_dict(torch.load(args.init, map_location="cpu"))
    opt = torch.optim.AdamW(net.parameters(), lr=args.lr, weight_decay=5e-4)
    steps = args.epochs * math.ceil(len(images) / args.batch)
    warmup = min(300, steps // 10)

    def lr_factor(k: int) -> float:  # linear warm-up, then cosine decay to zero
        return (k + 1) / warmup if k < warmup else 0.5 * (1 + math.cos(math.pi * (k - warmup) / (steps - warmup)))

    sched = torch.optim.lr_scheduler.LambdaLR(opt, lr_factor)
    started = time.perf_counter()
    history = []
    for epoch in range(args.epochs):
        order = rng.permutation(len(images))
        sums = {"loss": 0.0, "box": 0.0, "obj": 0.0, "cls": 0.0}
        for i in range(0, len(order), args.batch):
            idx = order[i:i + args.batch]
            loss, parts = detection_loss(net(to_input(images[idx])), [boxes[j] for j in idx], len(names))
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            sums["loss"] += loss.item() * len(idx)
            for k, v in parts.items():
                sums[k] += v * len(idx)
        row = {"epoch": epoch + 1, **{k: round(v / len(images), 4) for k, v in sums.items()},
               "minutes": round((time.perf_counter() - started) / 60, 1)}
        if val is not None:
            row["val_loss"] = round(evaluate_loss(net, *val, len(names), args.batch), 4)
        history.append(row)
        print(json.dumps(row), flush=True)
    weights = args.out.with_suffix(".pt")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), weights)
    export_onnx(net, names, args.out, {"train_images": len(images), "epochs": args.epochs,
                                       "final_loss": history[-1]["loss"]})
    print(f"wrote {args.out} and {weights}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
