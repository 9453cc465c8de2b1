//! Reading and writing RGB images: textures, environment maps and rendered films.
//!
//! Pixels are stored as linear RGB floats, row 0 at the top of the image. 8- and 16-bit files
//! (PNG, JPEG) are taken to be sRGB-encoded and are decoded to linear unless the caller asks for
//! the raw values (Mitsuba's `raw` texture flag); floating-point files (OpenEXR, Radiance HDR)
//! are linear already. Writers go through a temporary file in the destination directory that
//! is renamed into place, so a failed write never leaves a half-written image behind.

use std::path::{Path, PathBuf};

/// A linear RGB image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels, row by row from the top.
    pub data: Vec<[f32; 3]>,
}

impl RgbImage {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            data: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    /// The pixel in column `x`, row `y` (from the top).
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        self.data[y as usize * self.width as usize + x as usize]
    }

    fn flat(&self) -> Vec<f32> {
        self.data.iter().flatten().copied().collect()
    }
}

/// An image that cannot be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImageError {
    /// The file cannot be opened, created or renamed.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error (not a `source`: the message already shows it).
        error: std::io::Error,
    },
    /// The file is not an image in a supported format (PNG, JPEG, OpenEXR, Radiance HDR).
    #[error("{}: cannot decode image: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// The image cannot be encoded (for example, an empty image or a size mismatch).
    #[error("{}: cannot encode image: {message}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// sRGB transfer function, encoded value in `[0, 1]` to linear.
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Inverse sRGB transfer function, linear to encoded (not clamped).
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Reads an image as linear RGB; 8- and 16-bit files are sRGB-decoded.
pub fn read_rgb(path: &Path) -> Result<RgbImage, ImageError> {
    read_rgb_with(path, false)
}

/// Reads an image as RGB; with `raw`, 8- and 16-bit values are only scaled to `[0, 1]`
/// (no sRGB decoding), as for textures holding non-colour data.
pub fn read_rgb_with(path: &Path, raw: bool) -> Result<RgbImage, ImageError> {
    let decode_error = |e: &dyn std::fmt::Display| ImageError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let reader = image::ImageReader::open(path).map_err(|error| ImageError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let reader = reader
        .with_guessed_format()
        .map_err(|error| ImageError::Io {
            path: path.to_path_buf(),
            error,
        })?;
    let img = reader.decode().map_err(|e| decode_error(&e))?;
    let linear_file = matches!(
        img.color(),
        image::ColorType::Rgb32F | image::ColorType::Rgba32F
    );
    let decode = !raw && !linear_file;
    let (width, height) = (img.width(), img.height());
    let color = img.color();
    let data = if decode && color.bytes_per_pixel() == color.channel_count() {
        // 8-bit channels take one of 256 values: decode through a table rather than a
        // `powf` per channel, which dominated the loading of textured scenes.
        let table = srgb_table();
        img.to_rgb8()
            .pixels()
            .map(|p| p.0.map(|v| table[usize::from(v)]))
            .collect()
    } else {
        let buf = img.to_rgb32f();
        let decoded = |p: &image::Rgb<f32>| if decode { p.0.map(srgb_to_linear) } else { p.0 };
        buf.pixels().map(decoded).collect()
    };
    Ok(RgbImage {
        width,
        height,
        data,
    })
}

/// The linear value of every 8-bit sRGB code: `srgb_to_linear` of the float that the
/// decoder's own 8-bit to float conversion gives, so that the table changes no bit.
fn srgb_table() -> [f32; 256] {
    let codes = image::RgbImage::from_fn(256, 1, |x, _| image::Rgb([x as u8; 3]));
    let floats = image::DynamicImage::ImageRgb8(codes).to_rgb32f();
    std::array::from_fn(|i| srgb_to_linear(floats.get_pixel(i as u32, 0).0[0]))
}

/// Writes linear float RGB to an OpenEXR file, atomically.
pub fn write_exr(path: &Path, img: &RgbImage) -> Result<(), ImageError> {
    let buf = rgb_buffer::<f32>(path, img, img.flat())?;
    write_atomic(path, |tmp| {
        image::DynamicImage::ImageRgb32F(buf).save_with_format(tmp, image::ImageFormat::OpenExr)
    })
}

/// Writes an 8-bit sRGB PNG, atomically; pixels are scaled by `2^exposure` and clamped.
pub fn write_png(path: &Path, img: &RgbImage, exposure: f32) -> Result<(), ImageError> {
    let scale = exposure.exp2();
    let bytes = img
        .data
        .iter()
        .flatten()
        .map(|&v| {
            let e = linear_to_srgb((v * scale).max(0.0)).min(1.0);
            // NaN pixels become 0 rather than poisoning the file.
            (e * 255.0 + 0.5) as u8
        })
        .collect();
    let buf = rgb_buffer::<u8>(path, img, bytes)?;
    write_atomic(path, |tmp| {
        buf.save_with_format(tmp, image::ImageFormat::Png)
    })
}

fn rgb_buffer<T: image::Primitive>(
    path: &Path,
    img: &RgbImage,
    flat: Vec<T>,
) -> Result<image::ImageBuffer<image::Rgb<T>, Vec<T>>, ImageError>
where
    image::Rgb<T>: image::Pixel<Subpixel = T>,
{
    let encode_error = |message: String| ImageError::Encode {
        path: path.to_path_buf(),
        message,
    };
    if img.width == 0 || img.height == 0 {
        return Err(encode_error(format!(
            "empty image ({}x{})",
            img.width, img.height
        )));
    }
    let expected = img.width as usize * img.height as usize;
    if img.data.len() != expected {
        return Err(encode_error(format!(
            "{}x{} image has {} pixels, expected {expected}",
            img.width,
            img.height,
            img.data.len()
        )));
    }
    image::ImageBuffer::from_raw(img.width, img.height, flat)
        .ok_or_else(|| encode_error("pixel buffer size mismatch".into()))
}

/// Runs `write` on a temporary file beside `path`, then renames it to `path`; on failure the
/// temporary file is removed.
fn write_atomic(
    path: &Path,
    write: impl FnOnce(&Path) -> image::ImageResult<()>,
) -> Result<(), ImageError> {
    let name = path.file_name().ok_or_else(|| ImageError::Encode {
        path: path.to_path_buf(),
        message: "not a file name".into(),
    })?;
    // Unique per process and per call, so concurrent writers never share a temporary file.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}-{n}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = write(&tmp)
        .map_err(|e| match e {
            image::ImageError::IoError(error) => ImageError::Io {
                path: path.to_path_buf(),
                error,
            },
            e => ImageError::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            },
        })
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(|error| ImageError::Io {
                path: path.to_path_buf(),
                error,
            })
        });
    if result.is_err() {
        // Best effort: the temporary file may not exist if creating it failed.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scratch_dir(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("skeltrace-image-io-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn image_strategy(max_value: f32) -> impl Strategy<Value = RgbImage> {
        (1u32..6, 1u32..6).prop_flat_map(move |(w, h)| {
            prop::collection::vec(prop::array::uniform3(0.0f32..max_value), (w * h) as usize)
                .prop_map(move |data| RgbImage {
                    width: w,
                    height: h,
                    data,
                })
        })
    }

    #[test]
    fn srgb_curves_are_inverse_and_monotone() {
        let mut prev = -1.0;
        for i in 0..=1000 {
            let v = i as f32 / 1000.0;
            let l = srgb_to_linear(v);
            assert!(l > prev, "srgb_to_linear not increasing at {v}");
            prev = l;
            assert!((linear_to_srgb(l) - v).abs() < 1e-5, "round trip at {v}");
        }
        // The two branches meet continuously.
        let k = 0.04045;
        assert!((k / 12.92 - ((k + 0.055) / 1.055f32).powf(2.4)).abs() < 1e-6);
    }

    /// Every 8-bit code read through the table equals `srgb_to_linear` of its float value,
    /// in every 8-bit layout (grey, grey + alpha, RGB, RGBA).
    #[test]
    fn eight_bit_decoding_matches_the_transfer_function() {
        let dir = scratch_dir("lut");
        let grey = image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(16, 16, |x, y| {
            image::Luma([(16 * y + x) as u8])
        }));
        let layouts = [
            image::DynamicImage::ImageLumaA8(grey.to_luma_alpha8()),
            image::DynamicImage::ImageRgb8(grey.to_rgb8()),
            image::DynamicImage::ImageRgba8(grey.to_rgba8()),
            grey,
        ];
        for (k, img) in layouts.into_iter().enumerate() {
            let path = dir.join(format!("codes{k}.png"));
            img.save(&path).unwrap();
            let back = read_rgb(&path).unwrap();
            for (code, px) in back.data.iter().enumerate() {
                let want = srgb_to_linear(code as f32 / 255.0);
                assert_eq!(*px, [want; 3], "code {code} of layout {k}");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        #[test]
        fn exr_round_trip_is_exact(img in image_strategy(100.0)) {
            let dir = scratch_dir("exr");
            let path = dir.join("img.exr");
            write_exr(&path, &img).unwrap();
            let back = read_rgb(&path).unwrap();
            prop_assert_eq!(back, img);
        }

        #[test]
        fn png_round_trip_within_quantisation(img in image_strategy(1.0), exposure in -1.0f32..1.0) {
            let dir = scratch_dir("png");
            let path = dir.join("img.png");
            write_png(&path, &img, exposure).unwrap();
            let back = read_rgb(&path).unwrap();
            prop_assert_eq!((back.width, back.height), (img.width, img.height));
            let scale = exposure.exp2();
            for (a, b) in img.data.iter().zip(&back.data) {
                for c in 0..3 {
                    // Compare in the encoded domain, where the step is 1/255.
                    let want = linear_to_srgb(a[c] * scale).min(1.0);
                    prop_assert!((linear_to_srgb(b[c]) - want).abs() <= 0.5 / 255.0 + 1e-4);
                }
            }
            let raw = read_rgb_with(&path, true).unwrap();
            for (r, b) in raw.data.iter().zip(&back.data) {
                for c in 0..3 {
                    prop_assert!((srgb_to_linear(r[c]) - b[c]).abs() < 1e-6);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(150))]

        /// A corrupted EXR, PNG, HDR or JPEG is read or refused with an error naming the
        /// file; never a panic (textures and environment maps come from users' scenes).
        #[test]
        fn corrupted_images_give_an_error_naming_the_file_never_a_panic(
            img in image_strategy(4.0),
            format in 0usize..4,
            m in skeltrace_testdata::corrupt::mutation(),
        ) {
            let dir = scratch_dir("corrupt");
            let name = ["c.exr", "c.png", "c.hdr", "c.jpg"][format];
            let path = dir.join(name);
            match format {
                0 => write_exr(&path, &img).unwrap(),
                1 => write_png(&path, &img, 0.0).unwrap(),
                _ => {
                    let flat: Vec<f32> = img.data.iter().flatten().copied().collect();
                    let hdr = image::DynamicImage::ImageRgb32F(rgb_buffer(&path, &img, flat).unwrap());
                    let (buf, kind) = if format == 2 {
                        (hdr, image::ImageFormat::Hdr)
                    } else {
                        (image::DynamicImage::ImageRgb8(hdr.to_rgb8()), image::ImageFormat::Jpeg)
                    };
                    buf.save_with_format(&path, kind).unwrap();
                }
            }
            let bytes = std::fs::read(&path).unwrap();
            std::fs::write(&path, m.apply(&bytes)).unwrap();
            if let Err(e) = read_rgb(&path) {
                let msg = e.to_string();
                prop_assert!(msg.contains(name), "{msg:?} names the file");
            }
        }
    }

    #[test]
    fn rows_start_at_the_top() {
        let dir = scratch_dir("rows");
        let path = dir.join("rows.png");
        let mut img = RgbImage::new(2, 3);
        img.data[0] = [1.0, 0.0, 0.0]; // top-left
        img.data[5] = [0.0, 0.0, 1.0]; // bottom-right
        write_png(&path, &img, 0.0).unwrap();
        // Decode with the image crate directly: its row 0 is the file's first (top) row.
        let direct = image::open(&path).unwrap().to_rgb8();
        assert_eq!(direct.get_pixel(0, 0).0, [255, 0, 0]);
        assert_eq!(direct.get_pixel(1, 2).0, [0, 0, 255]);
        assert_eq!(read_rgb(&path).unwrap().pixel(1, 2), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn hdr_and_jpeg_are_read() {
        let dir = scratch_dir("formats");
        let pixels: Vec<image::Rgb<f32>> = (0..12)
            .map(|i| image::Rgb([i as f32 * 0.5, 1.0, 2.0]))
            .collect();
        let hdr_path = dir.join("img.hdr");
        let file = std::fs::File::create(&hdr_path).unwrap();
        image::codecs::hdr::HdrEncoder::new(file)
            .encode(&pixels, 4, 3)
            .unwrap();
        let hdr = read_rgb(&hdr_path).unwrap();
        assert_eq!((hdr.width, hdr.height), (4, 3));
        for (p, q) in pixels.iter().zip(&hdr.data) {
            for c in 0..3 {
                // RGBE keeps 8 bits of mantissa: relative error below 1/128.
                assert!(
                    (p.0[c] - q[c]).abs() <= p.0[c] / 128.0 + 1e-6,
                    "{p:?} vs {q:?}"
                );
            }
        }
        let grey = image::RgbImage::from_pixel(8, 8, image::Rgb([128, 128, 128]));
        let jpg_path = dir.join("img.jpg");
        grey.save_with_format(&jpg_path, image::ImageFormat::Jpeg)
            .unwrap();
        let jpg = read_rgb(&jpg_path).unwrap();
        let want = srgb_to_linear(128.0 / 255.0);
        assert!(jpg.data.iter().flatten().all(|&v| (v - want).abs() < 0.01));

        // 16-bit greyscale PNG: scaled by 1/65535, then sRGB-decoded (or not, when raw).
        let grey16 = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(3, 2, |x, y| {
            image::Luma([(x * 20000 + y * 5000) as u16])
        });
        let png16 = dir.join("grey16.png");
        grey16.save(&png16).unwrap();
        let decoded = read_rgb(&png16).unwrap();
        let raw = read_rgb_with(&png16, true).unwrap();
        for (i, (d, r)) in decoded.data.iter().zip(&raw.data).enumerate() {
            let (x, y) = (i as u32 % 3, i as u32 / 3);
            let v = (x * 20000 + y * 5000) as f32 / 65535.0;
            assert!((r[0] - v).abs() < 1e-6 && r[0] == r[2]);
            assert!((d[1] - srgb_to_linear(v)).abs() < 1e-6);
        }
    }

    #[test]
    fn errors_name_the_file_and_leave_nothing_behind() {
        let dir = scratch_dir("errors");
        let missing = dir.join("missing.png");
        let err = read_rgb(&missing).unwrap_err().to_string();
        assert!(err.contains("missing.png"), "{err}");

        let garbage = dir.join("garbage.png");
        std::fs::write(&garbage, b"not an image at all").unwrap();
        let err = read_rgb(&garbage).unwrap_err();
        assert!(matches!(err, ImageError::Decode { .. }), "{err}");
        assert!(err.to_string().contains("garbage.png"));

        let img = RgbImage::new(2, 2);
        let nowhere = dir.join("no-such-dir").join("out.exr");
        let err = write_exr(&nowhere, &img).unwrap_err().to_string();
        assert!(err.contains("out.exr"), "{err}");

        let bad = RgbImage {
            width: 3,
            height: 3,
            data: vec![[0.0; 3]; 4],
        };
        let out = dir.join("bad.png");
        assert!(matches!(
            write_png(&out, &bad, 0.0),
            Err(ImageError::Encode { .. })
        ));
        assert!(!out.exists());
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
}
