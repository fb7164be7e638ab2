#!/usr/bin/env python3
"""Peer check of `uvbot detect`: the same two models run by onnxruntime, with the families'
preprocessing (OpenCV's resize, as both families' own code uses) and decoding written here
independently in numpy. Prints one JSON line per image in `uvbot detect`'s format.

    pip install onnxruntime opencv-python-headless numpy
    python3 tools/peers/detect_onnxruntime.py MODEL.onnx IMAGE... [--score 0.25] [--anchors]

With `--anchors`, each line also holds `anchors`: every anchor scoring above the threshold before
suppression, as `[anchor index, class id, score, x0, y0, x1, y1]` in the network input's pixels
(a check of the runtime itself, below the decoding's choices). The fixtures of
`crates/uvbot-perception/tests/detect_peer.rs` are made this way (see its `data/onnxruntime/`).
"""
import json
import sys

import numpy as np
import onnxruntime as ort
import cv2

COCO = open(__file__.rsplit("/", 3)[0] + "/../shared/data/classes/coco80.txt").read().split("\n")


def iou(a, b):
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def nms(boxes, scores, classes, thr):
    order = sorted(range(len(scores)), key=lambda i: -scores[i])
    kept = []
    for i in order:
        if all(classes[k] != classes[i] or iou(boxes[k], boxes[i]) <= thr for k in kept):
            kept.append(i)
    return kept[:300]


def run(sess, path, score_thr, anchors=False):
    img = cv2.cvtColor(cv2.imread(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    h, w = img.shape[:2]
    inp = sess.get_inputs()[0]
    s = inp.shape[2]
    out_shape = sess.get_outputs()[0].shape
    yolov8 = out_shape[1] == 84
    r = min(s / h, s / w)
    if yolov8:
        nw, nh = round(w * r), round(h * r)
        left, top = round((s - nw) / 2 - 0.1), round((s - nh) / 2 - 0.1)
    else:
        nw, nh = int(w * r), int(h * r)
        left, top = 0, 0
    small = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_LINEAR) if (nw, nh) != (w, h) else img
    canvas = np.full((s, s, 3), 114, np.uint8)
    canvas[top:top + nh, left:left + nw] = small
    x = canvas.astype(np.float32)
    x = x / 255.0 if yolov8 else x[:, :, ::-1]
    x = np.ascontiguousarray(x.transpose(2, 0, 1)[None])
    out = sess.run(None, {inp.name: x})[0][0]
    if yolov8:
        out = out.T  # anchors × 84
        cls = out[:, 4:].argmax(1)
        sc = out[np.arange(len(out)), 4 + cls]
        xywh = out[:, :4]
    else:
        grids, strides = [], []
        for st in (8, 16, 32):
            n = s // st
            yv, xv = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
            grids.append(np.stack((xv, yv), 2).reshape(-1, 2))
            strides.append(np.full((n * n, 1), st))
        g, st = np.concatenate(grids), np.concatenate(strides)
        xy = (out[:, :2] + g) * st
        wh = np.exp(out[:, 2:4]) * st
        xywh = np.concatenate([xy, wh], 1)
        cls = out[:, 5:].argmax(1)
        sc = out[:, 4] * out[np.arange(len(out)), 5 + cls]
    keep = sc > score_thr
    index = np.nonzero(keep)[0]
    xywh, sc, cls = xywh[keep], sc[keep], cls[keep]
    boxes = [[cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2] for cx, cy, bw, bh in xywh.tolist()]
    raw = [[int(a), int(c), float(v)] + b for a, c, v, b in zip(index, cls, sc, boxes)]
    kept = nms(boxes, sc.tolist(), cls.tolist(), 0.7 if yolov8 else 0.45)
    dets = []
    for i in kept:
        b = boxes[i]
        b = [min(max((b[0] - left) / r, 0), w), min(max((b[1] - top) / r, 0), h),
             min(max((b[2] - left) / r, 0), w), min(max((b[3] - top) / r, 0), h)]
        dets.append({"class": COCO[cls[i]], "score": float(sc[i]), "box_xyxy_px": b})
    out = {"image": path, "detections": dets}
    if anchors:
        out["anchors"] = raw
    return out


def main():
    args = sys.argv[1:]
    score = 0.25
    if "--score" in args:
        i = args.index("--score")
        score = float(args[i + 1])
        del args[i:i + 2]
    anchors = "--anchors" in args
    if anchors:
        args.remove("--anchors")
    sess = ort.InferenceSession(args[0], providers=["CPUExecutionProvider"])
    for p in args[1:]:
        print(json.dumps(run(sess, p, score, anchors)))


if __name__ == "__main__":
    main()
