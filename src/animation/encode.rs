//! Animation containers for a sequence of equal-size RGB frames: APNG
//! (lossless, the `png` crate), GIF (256-colour palette per frame by
//! NeuQuant, the `gif` crate), MP4 (H.264 yuv420p by Debian's `ffmpeg` with
//! libx264: the encoder browsers play, maintained, from the package
//! registry; Rust H.264 encoders are either unmaintained or ship C sources
//! without a muxer) and the PNG frames as a zip (numbered with five digits,
//! as the original CLI names them).

use std::io::{Cursor, Write};

use image::RgbImage;
use serde::{Deserialize, Serialize};

use crate::error::Error;

pub const DEFAULT_FPS: u32 = 12;
pub const MAX_FPS: u32 = 100;
/// NeuQuant sampling (1 = best palette, 30 = fastest). Measured on 5IY4
/// turntables at 512², PSNR of the GIF frames against the lossless ones:
/// chalk (24 frames) 51.7 dB at 10, 52.6 dB at 1 for ~0.3 s more a frame,
/// 51.4 dB at 30; simple_surf tinted green (12 frames) 39.5 dB at 10.
pub const GIF_SPEED: i32 = 10;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    #[default]
    Apng,
    Gif,
    /// H.264 in MP4 (needs `ffmpeg`).
    Mp4,
    /// The PNG frames in a zip archive.
    Zip,
}

impl Format {
    pub fn media_type(self) -> &'static str {
        match self {
            Format::Apng => "image/apng",
            Format::Gif => "image/gif",
            Format::Mp4 => "video/mp4",
            Format::Zip => "application/zip",
        }
    }

    pub fn extension(self) -> &'static str {
        match self {
            Format::Apng => "png",
            Format::Gif => "gif",
            Format::Mp4 => "mp4",
            Format::Zip => "zip",
        }
    }
}

fn fail(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Encode(format!("{what}: {e}"))
}

fn check(frames: &[RgbImage], fps: u32) -> Result<(u32, u32), Error> {
    let first = frames
        .first()
        .ok_or_else(|| fail("animation", "no frames"))?;
    if frames.iter().any(|f| f.dimensions() != first.dimensions()) {
        return Err(fail("animation", "frames differ in size"));
    }
    if !(1..=MAX_FPS).contains(&fps) {
        return Err(Error::Options {
            option: "fps",
            message: format!("must be between 1 and {MAX_FPS}, got {fps}"),
        });
    }
    Ok(first.dimensions())
}

/// Encodes `frames` at `fps` frames per second, looping forever.
pub fn encode(frames: &[RgbImage], format: Format, fps: u32) -> Result<Vec<u8>, Error> {
    let (w, h) = check(frames, fps)?;
    match format {
        Format::Apng => apng(frames, w, h, fps),
        Format::Gif => gif(frames, w, h, fps),
        Format::Mp4 => mp4(frames, w, h, fps),
        Format::Zip => zip(frames),
    }
}

fn apng(frames: &[RgbImage], w: u32, h: u32, fps: u32) -> Result<Vec<u8>, Error> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::Filter::Paeth); // as encode::png (measured there)
    enc.set_animated(frames.len() as u32, 0)
        .map_err(|x| fail("APNG", x))?;
    enc.set_frame_delay(1, fps as u16)
        .map_err(|x| fail("APNG", x))?;
    let mut writer = enc.write_header().map_err(|x| fail("APNG", x))?;
    for f in frames {
        writer
            .write_image_data(f.as_raw())
            .map_err(|x| fail("APNG", x))?;
    }
    writer.finish().map_err(|x| fail("APNG", x))?;
    Ok(out)
}

fn gif(frames: &[RgbImage], w: u32, h: u32, fps: u32) -> Result<Vec<u8>, Error> {
    let (w16, h16) = (
        u16::try_from(w).map_err(|x| fail("GIF", x))?,
        u16::try_from(h).map_err(|x| fail("GIF", x))?,
    );
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w16, h16, &[]).map_err(|x| fail("GIF", x))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|x| fail("GIF", x))?;
        // GIF delays are in 1/100 s.
        let delay = (100.0 / fps as f32).round().max(1.0) as u16;
        for f in frames {
            let mut frame = gif::Frame::from_rgb_speed(w16, h16, f.as_raw(), GIF_SPEED);
            frame.delay = delay;
            enc.write_frame(&frame).map_err(|x| fail("GIF", x))?;
        }
    }
    Ok(out)
}

/// The ffmpeg to run: `PROT2PROT_FFMPEG`, else `ffmpeg` on the PATH.
fn ffmpeg() -> std::ffi::OsString {
    std::env::var_os("PROT2PROT_FFMPEG").unwrap_or_else(|| "ffmpeg".into())
}

fn mp4(frames: &[RgbImage], w: u32, h: u32, fps: u32) -> Result<Vec<u8>, Error> {
    let dir = tempfile::tempdir().map_err(|e| fail("MP4", e))?;
    let out = dir.path().join("out.mp4");
    let mut child = std::process::Command::new(ffmpeg())
        .args(["-hide_banner", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"])
        .args(["-s", &format!("{w}x{h}"), "-r", &fps.to_string(), "-i", "-"])
        // yuv420p needs even sides; CRF 18 is visually lossless for renders;
        // faststart puts the index first so browsers play while loading.
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-preset", "fast", "-crf", "18"])
        .args(["-pix_fmt", "yuv420p", "-movflags", "+faststart", "-y"])
        .arg(&out)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| {
            fail(
                "MP4",
                format!("cannot run ffmpeg ({e}); install it (Debian: apt-get install ffmpeg; `make setup` does) or set PROT2PROT_FFMPEG"),
            )
        })?;
    let mut stdin = child
        .stdin
        .take()
        .ok_or_else(|| fail("MP4", "ffmpeg has no stdin"))?;
    let written = frames.iter().try_for_each(|f| stdin.write_all(f.as_raw()));
    drop(stdin);
    let done = child.wait_with_output().map_err(|e| fail("MP4", e))?;
    if !done.status.success() || written.is_err() {
        return Err(fail(
            "MP4 (ffmpeg)",
            String::from_utf8_lossy(&done.stderr).trim().to_string(),
        ));
    }
    std::fs::read(&out).map_err(|e| fail("MP4", e))
}

/// The name of frame `k` in the zip (the original CLI's numbering).
pub fn frame_name(k: usize) -> String {
    format!("frame_{k:05}.png")
}

fn zip(frames: &[RgbImage]) -> Result<Vec<u8>, Error> {
    let mut zw = zip::ZipWriter::new(Cursor::new(Vec::new()));
    // PNG is compressed already: store.
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (k, f) in frames.iter().enumerate() {
        zw.start_file(frame_name(k), opts)
            .map_err(|x| fail("zip", x))?;
        zw.write_all(&crate::encode::png(f)?)
            .map_err(|x| fail("zip", x))?;
    }
    Ok(zw.finish().map_err(|x| fail("zip", x))?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(n: usize) -> Vec<RgbImage> {
        (0..n)
            .map(|k| {
                RgbImage::from_fn(32, 24, |x, y| {
                    image::Rgb([(x * 8) as u8, (y * 10) as u8, (k * 60) as u8])
                })
            })
            .collect()
    }

    #[test]
    fn apng_holds_every_frame_losslessly() {
        let fr = frames(3);
        let bytes = encode(&fr, Format::Apng, 12).unwrap();
        let mut dec = png::Decoder::new(Cursor::new(&bytes)).read_info().unwrap();
        let info = dec.info().animation_control.expect("acTL chunk");
        assert_eq!((info.num_frames, info.num_plays), (3, 0));
        let mut buf = vec![0; dec.output_buffer_size().unwrap()];
        for f in &fr {
            dec.next_frame(&mut buf).unwrap();
            assert_eq!(&buf[..], f.as_raw().as_slice());
        }
        // A still APNG viewer shows the first frame.
        assert_eq!(image::load_from_memory(&bytes).unwrap().to_rgb8(), fr[0]);
    }

    #[test]
    fn gif_holds_every_frame_with_its_delay() {
        let fr = frames(4);
        let bytes = encode(&fr, Format::Gif, 12).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(Cursor::new(bytes)).unwrap();
        let mut n = 0;
        while let Some(f) = dec.read_next_frame().unwrap() {
            assert_eq!((f.width, f.height, f.delay), (32, 24, 8));
            n += 1;
        }
        assert_eq!(n, 4);
    }

    #[test]
    fn zip_holds_numbered_pngs() {
        let fr = frames(2);
        let bytes = encode(&fr, Format::Zip, 12).unwrap();
        let mut z = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        assert_eq!(z.len(), 2);
        let mut png = Vec::new();
        std::io::Read::read_to_end(&mut z.by_name("frame_00001.png").unwrap(), &mut png).unwrap();
        assert_eq!(image::load_from_memory(&png).unwrap().to_rgb8(), fr[1]);
    }

    #[test]
    fn mp4_is_h264_yuv420p_with_every_frame() {
        let fr = frames(5);
        let bytes = encode(&fr, Format::Mp4, 12).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.mp4");
        std::fs::write(&path, &bytes).unwrap();
        let probe = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=codec_name,pix_fmt,nb_read_frames,width,height",
                "-of",
                "csv=p=0",
            ])
            .arg(&path)
            .output()
            .expect("ffprobe runs (make setup installs ffmpeg)");
        let out = String::from_utf8_lossy(&probe.stdout);
        assert_eq!(out.trim(), "h264,32,24,yuv420p,5", "{out}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(encode(&[], Format::Gif, 12).is_err());
        let e = encode(&frames(1), Format::Apng, 0).unwrap_err().to_string();
        assert!(e.contains("fps"), "{e}");
        let mut mixed = frames(2);
        mixed[1] = RgbImage::new(8, 8);
        assert!(encode(&mixed, Format::Zip, 12).is_err());
    }
}
