//! Reading and writing RGB images: textures, environment maps and rendered films.
//!
//! Pixels are stored as linear RGB floats, row 0 at the top of the image, or, for textures read
//! from 8-bit files, as each channel's byte and a table of the 256 values they stand for. The
//! formats are Mitsuba 3's: 8- and 16-bit files (PNG, JPEG, TGA, BMP, PPM/PGM) are taken to
//! be sRGB-encoded and are decoded to linear unless the caller asks for the raw values
//! (Mitsuba's `raw` texture flag); floating-point files (OpenEXR, Radiance HDR, PFM) are
//! linear already. Writers go through a temporary file in the
//! destination directory that is renamed into place, so a failed write never leaves a
//! half-written image behind.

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
    /// The file is not an image in a supported format (PNG, JPEG, TGA, BMP, PPM/PGM,
    /// OpenEXR, Radiance HDR, PFM).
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

/// An 8-bit image held as its codes: each channel of each pixel is a byte indexing one table
/// of 256 values, a quarter of the memory of float pixels. Texture lookups land at random
/// places of large images, so their cost is cache misses, which this cuts.
#[derive(Clone, Debug, PartialEq)]
pub struct PalettedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The value of every code: sRGB-decoded to linear, or only scaled to `[0, 1]` (raw).
    pub table: Box<[f32; 256]>,
    /// `width * height` pixels' codes, row by row from the top.
    pub codes: Vec<[u8; 3]>,
}

impl PalettedImage {
    /// Pixel `i` in row-major order.
    #[inline]
    pub fn get(&self, i: usize) -> [f32; 3] {
        self.codes[i].map(|c| self.table[usize::from(c)])
    }
}

/// An image as read for a texture: 8-bit files keep their codes (see [`read_texels`]).
#[derive(Clone, Debug, PartialEq)]
pub enum TexelImage {
    /// An 8-bit file (PNG, JPEG): codes into a table of 256 values.
    Paletted(PalettedImage),
    /// Any other file (16-bit PNG, OpenEXR, Radiance HDR): float pixels.
    Full(RgbImage),
}

impl TexelImage {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        match self {
            TexelImage::Paletted(img) => img.width,
            TexelImage::Full(img) => img.width,
        }
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        match self {
            TexelImage::Paletted(img) => img.height,
            TexelImage::Full(img) => img.height,
        }
    }

    /// The number of pixels.
    pub fn len(&self) -> usize {
        match self {
            TexelImage::Paletted(img) => img.codes.len(),
            TexelImage::Full(img) => img.data.len(),
        }
    }

    /// Whether the image has no pixels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Pixel `i` in row-major order, as a float triple whichever the storage.
    #[inline]
    pub fn get(&self, i: usize) -> [f32; 3] {
        match self {
            TexelImage::Paletted(img) => img.get(i),
            TexelImage::Full(img) => img.data[i],
        }
    }

    /// The image as float pixels.
    pub fn into_rgb(self) -> RgbImage {
        match self {
            TexelImage::Paletted(img) => RgbImage {
                width: img.width,
                height: img.height,
                data: (0..img.codes.len()).map(|i| img.get(i)).collect(),
            },
            TexelImage::Full(img) => img,
        }
    }
}

impl From<RgbImage> for TexelImage {
    fn from(img: RgbImage) -> Self {
        TexelImage::Full(img)
    }
}

/// Reads an image as linear RGB; 8- and 16-bit files are sRGB-decoded.
pub fn read_rgb(path: &Path) -> Result<RgbImage, ImageError> {
    read_rgb_with(path, false)
}

/// Reads an image as RGB; with `raw`, 8- and 16-bit values are only scaled to `[0, 1]`
/// (no sRGB decoding), as for textures holding non-colour data. The floats of
/// [`read_texels`], so a texture's values are the same whichever reads it.
pub fn read_rgb_with(path: &Path, raw: bool) -> Result<RgbImage, ImageError> {
    read_texels(path, raw).map(TexelImage::into_rgb)
}

/// Reads an image for a texture: 8-bit files (grey or RGB, with or without alpha, which is
/// dropped) as their codes and a table, so that their float pixels are never built (they
/// were four times the memory, and finding the codes again from them took longer than the
/// rest of a texture's loading); other files as floats.
pub fn read_texels(path: &Path, raw: bool) -> Result<TexelImage, ImageError> {
    use image::ColorType;
    let img = decode(path)?;
    let color = img.color();
    if matches!(
        color,
        ColorType::L8 | ColorType::La8 | ColorType::Rgb8 | ColorType::Rgba8
    ) {
        let rgb = img.into_rgb8();
        return Ok(TexelImage::Paletted(PalettedImage {
            width: rgb.width(),
            height: rgb.height(),
            table: Box::new(code_table(color, raw)),
            codes: rgb.as_raw().as_chunks::<3>().0.to_vec(),
        }));
    }
    let linear_file = matches!(color, ColorType::Rgb32F | ColorType::Rgba32F);
    let srgb_decode = !raw && !linear_file;
    let buf = img.to_rgb32f();
    let decoded = |p: &image::Rgb<f32>| {
        if srgb_decode {
            p.0.map(srgb_to_linear)
        } else {
            p.0
        }
    };
    Ok(TexelImage::Full(RgbImage {
        width: buf.width(),
        height: buf.height(),
        data: buf.pixels().map(decoded).collect(),
    }))
}

/// The decoded file, its format guessed from its contents (from its extension when they do
/// not tell).
fn decode(path: &Path) -> Result<image::DynamicImage, ImageError> {
    let io_error = |error| ImageError::Io {
        path: path.to_path_buf(),
        error,
    };
    let decode_error = |message| ImageError::Decode {
        path: path.to_path_buf(),
        message,
    };
    let bytes = std::fs::read(path).map_err(io_error)?;
    if bytes.starts_with(b"PF\n") || bytes.starts_with(b"Pf\n") {
        return decode_pfm(&bytes).map_err(decode_error);
    }
    if image::guess_format(&bytes).is_ok_and(|f| f == image::ImageFormat::Jpeg) {
        if let Some(img) = decode_jpeg(&bytes).map_err(decode_error)? {
            return Ok(img);
        }
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(with_radiance_signature(bytes)));
    if let Ok(format) = image::ImageFormat::from_path(path) {
        reader.set_format(format);
    }
    reader
        .with_guessed_format()
        .map_err(io_error)?
        .decode()
        .map_err(|e| decode_error(e.to_string()))
}

/// An 8-bit grey or RGB JPEG decoded with the `jpeg-decoder` crate, whose chroma upsampling
/// is libjpeg-turbo's (Mitsuba's decoder) to within a tenth of a code on 4:2:0 files, the
/// commonest kind: the `image` crate's zune-jpeg rounds the upsampled chroma twice and
/// shifts every pixel by about +0.36 / −0.26 / +0.46 codes (R / G / B; eighth session,
/// against libjpeg-turbo on a noisy colour image), 0.3-0.9 % in linear terms. `None` for the
/// other layouts (CMYK, 16-bit), which the `image` crate reads.
fn decode_jpeg(bytes: &[u8]) -> Result<Option<image::DynamicImage>, String> {
    use jpeg_decoder::PixelFormat;
    let mut decoder = jpeg_decoder::Decoder::new(bytes);
    // The header first, so that the other layouts are decoded once, by the image crate.
    decoder.read_info().map_err(|e| e.to_string())?;
    let info = decoder.info().ok_or("JPEG without a frame header")?;
    let grey = match info.pixel_format {
        PixelFormat::L8 => true,
        PixelFormat::RGB24 => false,
        PixelFormat::L16 | PixelFormat::CMYK32 => return Ok(None),
    };
    let pixels = decoder.decode().map_err(|e| e.to_string())?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    let image = if grey {
        image::ImageBuffer::from_raw(w, h, pixels).map(image::DynamicImage::ImageLuma8)
    } else {
        image::ImageBuffer::from_raw(w, h, pixels).map(image::DynamicImage::ImageRgb8)
    };
    image
        .map(Some)
        .ok_or_else(|| "JPEG pixel data shorter than its size".to_string())
}

/// A portable float map (the `image` crate has no PFM decoder): the header `PF` (RGB) or
/// `Pf` (grey), the width and height, and a scale whose sign gives the byte order
/// (negative: little endian), each on its own line; then the rows of 32-bit floats from the
/// bottom of the image up.
fn decode_pfm(bytes: &[u8]) -> Result<image::DynamicImage, String> {
    let mut fields = Vec::with_capacity(4);
    let mut rest = bytes;
    while fields.len() < 4 {
        let token_start = rest
            .iter()
            .position(|b| !b.is_ascii_whitespace())
            .ok_or("PFM header ends early")?;
        rest = &rest[token_start..];
        let len = rest
            .iter()
            .position(|b| b.is_ascii_whitespace())
            .ok_or("PFM header ends early")?;
        fields.push(std::str::from_utf8(&rest[..len]).map_err(|_| "PFM header is not text")?);
        // Exactly one whitespace byte ends the header before the data.
        rest = &rest[len + 1..];
    }
    let channels = if fields[0] == "PF" { 3 } else { 1 };
    let number = |i: usize, what: &str| -> Result<u32, String> {
        match fields[i].parse::<u32>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(format!(
                "PFM {what} '{}' is not a positive integer",
                fields[i]
            )),
        }
    };
    let (width, height) = (number(1, "width")?, number(2, "height")?);
    let scale: f32 = fields[3]
        .parse()
        .map_err(|_| format!("PFM scale '{}' is not a number", fields[3]))?;
    let row_len = width as usize * channels;
    let count = row_len
        .checked_mul(height as usize)
        .filter(|n| n.checked_mul(4).is_some_and(|b| b <= rest.len()))
        .ok_or_else(|| {
            format!(
                "PFM data holds {} bytes, {width} × {height} × {channels} floats need more",
                rest.len()
            )
        })?;
    let float = |b: &[u8; 4]| {
        if scale < 0.0 {
            f32::from_le_bytes(*b)
        } else {
            f32::from_be_bytes(*b)
        }
    };
    let floats: Vec<f32> = rest[..count * 4]
        .as_chunks::<4>()
        .0
        .iter()
        .map(float)
        .collect();
    // Rows bottom-up in the file, top-down here; grey replicated to RGB.
    let data: Vec<f32> = floats
        .chunks_exact(row_len)
        .rev()
        .flat_map(|row| {
            row.chunks_exact(channels)
                .flat_map(|p| [p[0], p[channels / 2], p[channels - 1]])
        })
        .collect();
    image::ImageBuffer::from_raw(width, height, data)
        .map(image::DynamicImage::ImageRgb32F)
        .ok_or_else(|| "PFM size overflows".to_string())
}

/// The bytes of an image file, a Radiance HDR file's `#?RGBE` signature replaced by
/// `#?RADIANCE`, the only one the decoder accepts. Both are in use: Mitsuba 3 and other
/// writers put `#?RGBE`, and readers such as Mitsuba's and stb_image take either.
fn with_radiance_signature(bytes: Vec<u8>) -> Vec<u8> {
    const RGBE: &[u8] = b"#?RGBE";
    match bytes.strip_prefix(RGBE) {
        Some(rest) if rest.first() == Some(&b'\n') => [b"#?RADIANCE".as_slice(), rest].concat(),
        _ => bytes,
    }
}

/// The value of every 8-bit code of a file in `layout`, as reading it to floats gives it.
/// With sRGB decoding, the codes are taken to RGB bytes (a copy for RGB files, channel
/// replication for grey ones), then to floats by the decoder's RGB conversion, then decoded;
/// raw, they are taken to floats from the file's own layout, which for grey files multiplies
/// by 1/255 where RGB divides by 255 (the last bit differs for some codes). Decoding through
/// a table rather than a `powf` per channel: the latter dominated loading textured scenes.
fn code_table(layout: image::ColorType, raw: bool) -> [f32; 256] {
    use image::{ColorType, DynamicImage as D, ImageBuffer};
    let code = |x: u32| x as u8;
    let probe = match if raw { layout } else { ColorType::Rgb8 } {
        ColorType::L8 => D::ImageLuma8(ImageBuffer::from_fn(256, 1, |x, _| image::Luma([code(x)]))),
        ColorType::La8 => D::ImageLumaA8(ImageBuffer::from_fn(256, 1, |x, _| {
            image::LumaA([code(x); 2])
        })),
        ColorType::Rgb8 => D::ImageRgb8(ImageBuffer::from_fn(256, 1, |x, _| {
            image::Rgb([code(x); 3])
        })),
        _ => D::ImageRgba8(ImageBuffer::from_fn(256, 1, |x, _| {
            image::Rgba([code(x); 4])
        })),
    };
    let floats = probe.to_rgb32f();
    std::array::from_fn(|i| {
        let v = floats.get_pixel(i as u32, 0).0[0];
        if raw {
            v
        } else {
            srgb_to_linear(v)
        }
    })
}

/// Writes linear float RGB to an OpenEXR file, atomically.
pub fn write_exr(path: &Path, img: &RgbImage) -> Result<(), ImageError> {
    let buf = rgb_buffer::<f32>(path, img, img.flat())?;
    write_atomic(path, |tmp| {
        image::DynamicImage::ImageRgb32F(buf).save_with_format(tmp, image::ImageFormat::OpenExr)
    })
}

/// The 8-bit sRGB codes of `img`'s channels (row by row, RGB) that [`write_png`] stores:
/// pixels scaled by `2^exposure` and clamped.
pub fn to_srgb8(img: &RgbImage, exposure: f32) -> Vec<u8> {
    let scale = exposure.exp2();
    img.data
        .iter()
        .flatten()
        // The codes of the 8-bit MSE (NaN pixels become 0 rather than poisoning the file).
        .map(|&v| crate::metrics::srgb8(v * scale))
        .collect()
}

/// Writes an 8-bit sRGB PNG, atomically; pixels are scaled by `2^exposure` and clamped.
pub fn write_png(path: &Path, img: &RgbImage, exposure: f32) -> Result<(), ImageError> {
    let bytes = to_srgb8(img, exposure);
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

    /// A random 8-bit image in one of the four 8-bit layouts (grey, grey + alpha, RGB, RGBA).
    fn eight_bit_image_strategy() -> impl Strategy<Value = image::DynamicImage> {
        (1u32..9, 1u32..9, 0usize..4).prop_flat_map(|(w, h, layout)| {
            let channels = [1, 2, 3, 4][layout];
            prop::collection::vec(any::<u8>(), (w * h) as usize * channels).prop_map(move |bytes| {
                use image::DynamicImage as D;
                match channels {
                    1 => D::ImageLuma8(image::ImageBuffer::from_raw(w, h, bytes).unwrap()),
                    2 => D::ImageLumaA8(image::ImageBuffer::from_raw(w, h, bytes).unwrap()),
                    3 => D::ImageRgb8(image::ImageBuffer::from_raw(w, h, bytes).unwrap()),
                    _ => D::ImageRgba8(image::ImageBuffer::from_raw(w, h, bytes).unwrap()),
                }
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// An 8-bit PNG, TGA or BMP (or JPEG, PGM or PPM, for the layouts they hold) is read
        /// as codes whose values are, bit for bit, those of converting the decoded file to
        /// floats with the `image` crate and sRGB-decoding them (unless raw), as
        /// `read_rgb_with` did before the codes were kept, and as it still does. (Which
        /// decoder gives the bytes is `jpegs_decode_as_libjpeg_turbo`'s business.)
        #[test]
        fn eight_bit_files_are_paletted_with_the_float_values(
            img in eight_bit_image_strategy(), format in 0usize..5, raw: bool,
        ) {
            let dir = scratch_dir("paletted");
            let (grey, rgb) = (img.color() == image::ColorType::L8, img.color() == image::ColorType::Rgb8);
            let name = match format {
                1 if grey || rgb => "img.jpg",
                2 => "img.tga",
                3 => "img.bmp",
                4 if grey => "img.pgm",
                4 if rgb => "img.ppm",
                _ => "img.png",
            };
            let path = dir.join(name);
            img.save(&path).unwrap();
            // `read_rgb_with` before the codes were kept: raw, the decoder's float conversion;
            // otherwise that of the RGB bytes, sRGB-decoded.
            let decoded = decode(&path).unwrap();
            let want: Vec<[f32; 3]> = if raw {
                decoded.to_rgb32f().pixels().map(|p| p.0).collect()
            } else {
                let rgb = image::DynamicImage::ImageRgb8(decoded.to_rgb8()).to_rgb32f();
                rgb.pixels().map(|p| p.0.map(srgb_to_linear)).collect()
            };
            let bits = |px: &[[f32; 3]]| px.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
            let texels = read_texels(&path, raw).unwrap();
            let TexelImage::Paletted(paletted) = &texels else {
                return Err(TestCaseError::fail(format!("{:?} not paletted", img.color())));
            };
            prop_assert_eq!((paletted.width, paletted.height), (img.width(), img.height()));
            let got: Vec<[f32; 3]> = (0..texels.len()).map(|i| texels.get(i)).collect();
            prop_assert_eq!(bits(&got), bits(&want));
            prop_assert_eq!(bits(&read_rgb_with(&path, raw).unwrap().data), bits(&want));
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

        /// A corrupted EXR, PNG, HDR, JPEG or PFM is read or refused with an error naming the
        /// file; never a panic (textures and environment maps come from users' scenes).
        #[test]
        fn corrupted_images_give_an_error_naming_the_file_never_a_panic(
            img in image_strategy(4.0),
            format in 0usize..5,
            m in skeltrace_testdata::corrupt::mutation(),
        ) {
            let dir = scratch_dir("corrupt");
            let name = ["c.exr", "c.png", "c.hdr", "c.jpg", "c.pfm"][format];
            let path = dir.join(name);
            match format {
                0 => write_exr(&path, &img).unwrap(),
                1 => write_png(&path, &img, 0.0).unwrap(),
                4 => std::fs::write(&path, pfm_bytes(&img, false, true)).unwrap(),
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

    /// `img` as a PFM file: colour (`PF`) or, when `grey`, its first channel (`Pf`); little
    /// or big endian; rows from the bottom up.
    fn pfm_bytes(img: &RgbImage, grey: bool, little_endian: bool) -> Vec<u8> {
        let tag = if grey { "Pf" } else { "PF" };
        let scale = if little_endian { "-1.0" } else { "1.0" };
        let mut bytes = format!("{tag}\n{} {}\n{scale}\n", img.width, img.height).into_bytes();
        for row in img.data.chunks(img.width as usize).rev() {
            for p in row {
                for &v in if grey { &p[..1] } else { &p[..] } {
                    bytes.extend(if little_endian {
                        v.to_le_bytes()
                    } else {
                        v.to_be_bytes()
                    });
                }
            }
        }
        bytes
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// PFM files (colour or grey, either byte order) are read exactly, top row first,
        /// and linear (no sRGB decoding), raw or not.
        #[test]
        fn pfm_files_are_read_exactly(img in image_strategy(100.0), grey: bool, le: bool, raw: bool) {
            let dir = scratch_dir("pfm");
            let path = dir.join("img.pfm");
            std::fs::write(&path, pfm_bytes(&img, grey, le)).unwrap();
            let back = read_rgb_with(&path, raw).unwrap();
            let want: Vec<[f32; 3]> = if grey {
                img.data.iter().map(|p| [p[0]; 3]).collect()
            } else {
                img.data.clone()
            };
            prop_assert_eq!(back, RgbImage { data: want, ..img });
        }
    }

    #[test]
    fn broken_pfm_headers_are_named() {
        let dir = scratch_dir("pfm-bad");
        let path = dir.join("bad.pfm");
        let img = RgbImage::new(3, 2);
        let good = pfm_bytes(&img, false, true);
        for (bytes, says) in [
            (b"PF\n0 2\n-1.0\n".to_vec(), "width '0'"),
            (b"PF\n3 x\n-1.0\n".to_vec(), "height 'x'"),
            (b"PF\n3 2\nscale\n".to_vec(), "scale 'scale'"),
            (b"PF\n3 2".to_vec(), "ends early"),
            (good[..good.len() - 1].to_vec(), "floats need more"),
        ] {
            std::fs::write(&path, bytes).unwrap();
            let msg = read_rgb(&path).unwrap_err().to_string();
            assert!(msg.contains("bad.pfm") && msg.contains(says), "{msg}");
        }
    }

    /// JPEGs decode as libjpeg-turbo (Mitsuba's decoder) decodes them: on a noisy colour
    /// image with 4:2:0 chroma, every channel's mean code within 0.15 of libjpeg-turbo's
    /// (the `image` crate's decoder was 0.26-0.46 off) and no code more than 3 away; with
    /// 4:4:4 chroma, means within 0.05. References by `scripts/jpeg_reference.py`.
    #[test]
    fn jpegs_decode_as_libjpeg_turbo() {
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/jpeg");
        for (name, mean_bound) in [("c420", 0.15), ("c444", 0.05)] {
            let want = image::open(data.join(format!("{name}_libjpeg.png"))).unwrap();
            let TexelImage::Paletted(got) =
                read_texels(&data.join(format!("{name}.jpg")), true).unwrap()
            else {
                panic!("{name}.jpg is not read as 8-bit codes");
            };
            let want = want.to_rgb8();
            assert_eq!((got.width, got.height), want.dimensions());
            let mut sum = [0i64; 3];
            for (g, w) in got.codes.iter().zip(want.pixels()) {
                for c in 0..3 {
                    let d = i64::from(g[c]) - i64::from(w.0[c]);
                    assert!(d.abs() <= 3, "{name}: code off by {d}");
                    sum[c] += d;
                }
            }
            let n = got.codes.len() as f64;
            let means = sum.map(|s| s as f64 / n);
            assert!(
                means.iter().all(|m| m.abs() <= mean_bound),
                "{name}: mean shifts {means:?}"
            );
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
        // The same file with the `#?RGBE` signature Mitsuba 3 writes reads the same.
        let bytes = std::fs::read(&hdr_path).unwrap();
        let rest = bytes.strip_prefix(b"#?RADIANCE".as_slice()).unwrap();
        let rgbe_path = dir.join("rgbe.hdr");
        std::fs::write(&rgbe_path, [b"#?RGBE".as_slice(), rest].concat()).unwrap();
        assert_eq!(read_rgb(&rgbe_path).unwrap(), hdr);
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
        // Only 8-bit files are held as codes.
        for path in [&png16, &hdr_path] {
            assert!(matches!(read_texels(path, false), Ok(TexelImage::Full(_))));
        }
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
