//! Each detector family's input: the image scaled into the square input, padded with grey 114,
//! as a planar (CHW) float tensor, and the mapping back to the original image's pixels.

use image::RgbImage;

/// How an image was placed in the network's square input: input px = original px × `scale` + pad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Scale from original to input pixels.
    pub scale: f64,
    /// Left padding, input pixels.
    pub pad_x: f64,
    /// Top padding, input pixels.
    pub pad_y: f64,
    /// Original image width, px.
    pub width: u32,
    /// Original image height, px.
    pub height: u32,
}

impl Placement {
    /// A box in input pixels back in the original image's pixels, clipped to the image.
    pub fn to_original(&self, b: [f64; 4]) -> [f64; 4] {
        let (w, h) = (self.width as f64, self.height as f64);
        let x = |v: f64| ((v - self.pad_x) / self.scale).clamp(0.0, w);
        let y = |v: f64| ((v - self.pad_y) / self.scale).clamp(0.0, h);
        [x(b[0]), y(b[1]), x(b[2]), y(b[3])]
    }
}

/// The grey both families pad with.
const PAD: u8 = 114;

/// Ultralytics' letterbox (YOLOv8): scaled by `min(S/h, S/w)` to `round(w·r) × round(h·r)`,
/// centred with the odd pixel of padding at the bottom/right, RGB, values / 255.
pub fn letterbox_rgb01(img: &RgbImage, size: u32) -> (Vec<f32>, Placement) {
    let (w, h) = img.dimensions();
    let r = (size as f64 / h as f64).min(size as f64 / w as f64);
    let nw = (w as f64 * r).round_ties_even() as u32;
    let nh = (h as f64 * r).round_ties_even() as u32;
    let dw = (size - nw) as f64 / 2.0;
    let dh = (size - nh) as f64 / 2.0;
    let left = (dw - 0.1).round_ties_even() as u32;
    let top = (dh - 0.1).round_ties_even() as u32;
    let resized = resize_bilinear(img, nw, nh);
    let tensor = planar(&resized, size, left, top, [0, 1, 2], 255.0);
    let placement = Placement {
        scale: r,
        pad_x: left as f64,
        pad_y: top as f64,
        width: w,
        height: h,
    };
    (tensor, placement)
}

/// YOLOX's `preproc`: scaled by `min(S/h, S/w)` to `⌊w·r⌋ × ⌊h·r⌋`, placed top-left, BGR, 0–255.
pub fn topleft_bgr255(img: &RgbImage, size: u32) -> (Vec<f32>, Placement) {
    let (w, h) = img.dimensions();
    let r = (size as f64 / h as f64).min(size as f64 / w as f64);
    let nw = ((w as f64 * r) as u32).clamp(1, size);
    let nh = ((h as f64 * r) as u32).clamp(1, size);
    let resized = resize_bilinear(img, nw, nh);
    let tensor = planar(&resized, size, 0, 0, [2, 1, 0], 1.0);
    let placement = Placement {
        scale: r,
        pad_x: 0.0,
        pad_y: 0.0,
        width: w,
        height: h,
    };
    (tensor, placement)
}

/// `img` into a `3 × size × size` planar tensor at (`left`, `top`), grey elsewhere; plane `c`
/// takes the image's channel `order[c]`, divided by `divisor`.
fn planar(
    img: &RgbImage,
    size: u32,
    left: u32,
    top: u32,
    order: [usize; 3],
    divisor: f32,
) -> Vec<f32> {
    let s = size as usize;
    let mut t = vec![PAD as f32 / divisor; 3 * s * s];
    for (x, y, px) in img.enumerate_pixels() {
        let (ix, iy) = ((x + left) as usize, (y + top) as usize);
        if ix >= s || iy >= s {
            continue;
        }
        for (c, &src) in order.iter().enumerate() {
            t[c * s * s + iy * s + ix] = px.0[src] as f32 / divisor;
        }
    }
    t
}

/// Bilinear resampling with pixel centres aligned (OpenCV's `INTER_LINEAR` sampling positions:
/// `src = (dst + ½)·(src size / dst size) − ½`, clamped at the edges; no antialiasing), rounded
/// to 8 bits. OpenCV computes the weights in 11-bit fixed point; this is in floating point, so
/// the two can differ by one level on some pixels. The image itself when the size is unchanged.
pub fn resize_bilinear(img: &RgbImage, nw: u32, nh: u32) -> RgbImage {
    let (w, h) = img.dimensions();
    if (w, h) == (nw, nh) {
        return img.clone();
    }
    let taps = |dst: u32, src_len: u32, dst_len: u32| {
        let f = ((dst as f64 + 0.5) * src_len as f64 / dst_len as f64 - 0.5).max(0.0);
        let i0 = (f.floor() as u32).min(src_len - 1);
        let i1 = (i0 + 1).min(src_len - 1);
        (i0, i1, (f - i0 as f64).clamp(0.0, 1.0))
    };
    let xs: Vec<_> = (0..nw).map(|x| taps(x, w, nw)).collect();
    RgbImage::from_fn(nw, nh, |x, y| {
        let (y0, y1, fy) = taps(y, h, nh);
        let (x0, x1, fx) = xs[x as usize];
        let mut out = [0u8; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let p = |xx, yy| img.get_pixel(xx, yy).0[c] as f64;
            let top = p(x0, y0) * (1.0 - fx) + p(x1, y0) * fx;
            let bottom = p(x0, y1) * (1.0 - fx) + p(x1, y1) * fx;
            *o = (top * (1.0 - fy) + bottom * fy).round().clamp(0.0, 255.0) as u8;
        }
        image::Rgb(out)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letterbox_of_a_tum_frame_pads_80_rows_above_and_below() {
        let img = RgbImage::from_pixel(640, 480, image::Rgb([255, 0, 51]));
        let (t, p) = letterbox_rgb01(&img, 640);
        assert_eq!((p.scale, p.pad_x, p.pad_y), (1.0, 0.0, 80.0));
        let plane = 640 * 640;
        assert_eq!(t[79 * 640], 114.0 / 255.0, "row 79 is padding");
        assert_eq!(t[80 * 640], 1.0, "row 80 is the image's red");
        assert_eq!(t[2 * plane + 80 * 640], 51.0 / 255.0, "third plane is blue");
        assert_eq!(t[559 * 640], 1.0);
        assert_eq!(t[560 * 640], 114.0 / 255.0);
        assert_eq!(
            p.to_original([10.0, 90.0, 20.0, 600.0]),
            [10.0, 10.0, 20.0, 480.0]
        );
    }

    #[test]
    fn yolox_input_is_bgr_top_left_at_0_65() {
        let img = RgbImage::from_pixel(640, 480, image::Rgb([10, 20, 30]));
        let (t, p) = topleft_bgr255(&img, 416);
        assert_eq!(p.scale, 0.65);
        let plane = 416 * 416;
        assert_eq!(t[0], 30.0, "first plane is blue");
        assert_eq!(t[2 * plane], 10.0);
        assert_eq!(
            t[311 * 416],
            30.0,
            "row 311 is the last image row (480·0.65 = 312)"
        );
        assert_eq!(t[312 * 416], 114.0);
        let b = p.to_original([0.0, 0.0, 416.0, 312.0]);
        assert!((b[2] - 640.0).abs() < 1e-9 && (b[3] - 480.0).abs() < 1e-9);
    }

    #[test]
    fn bilinear_reproduces_a_linear_ramp_and_halves_by_averaging() {
        // A ramp along x sampled at the OpenCV positions stays a ramp away from the clamped edge.
        let img = RgbImage::from_fn(100, 4, |x, _| image::Rgb([(2 * x) as u8, 0, 0]));
        let out = resize_bilinear(&img, 50, 2);
        for x in 0..49 {
            // dst x ↔ src 2x + 0.5: value 4x + 1.
            assert_eq!(out.get_pixel(x, 0).0[0] as i32, 4 * x as i32 + 1, "x = {x}");
        }
        let checker = RgbImage::from_fn(8, 8, |x, y| {
            image::Rgb([if (x + y) % 2 == 0 { 200 } else { 100 }; 3])
        });
        let half = resize_bilinear(&checker, 4, 4);
        assert!(half.pixels().all(|p| p.0[0] == 150));
    }
}
