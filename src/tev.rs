//! A client for the [tev](https://github.com/Tom94/tev) HDR viewer's TCP protocol, so that a
//! render can be watched as it converges (pbrt-v4's `--display-server`).
//!
//! tev listens on `HOST:PORT` (by default `127.0.0.1:14158`) for packets of the form
//! `u32 length (of the whole packet, these 4 bytes included) · u8 type · payload`, every integer
//! little-endian, strings NUL-terminated, booleans one byte. Two packet types are enough:
//!
//! * `CreateImage` (4): `grab_focus: bool, name: str, width: i32, height: i32, channels: i32,
//!   channel names: str × channels` — opens (or replaces) an image of that size, all black;
//! * `UpdateImageV3` (6): `grab_focus: bool, name: str, channels: i32, channel names: str ×
//!   channels, x: i32, y: i32, width: i32, height: i32, offsets: i64 × channels, strides: i64 ×
//!   channels, data: f32 × …` — writes a rectangle; channel `c` of the rectangle's pixel `p`
//!   (row-major) is `data[offsets[c] + p · strides[c]]`, so interleaved RGB is offsets 0, 1, 2
//!   and stride 3.
//!
//! Updates are sent in strips of whole rows of at most [`STRIP_FLOATS`] floats, so that no
//! packet outgrows tev's receive buffer (1 MiB, which it would otherwise have to regrow) and a
//! large image appears progressively. Nothing here prints; errors are returned.

use std::io::{self, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use crate::image_io::Image;

/// Packet type of `CreateImage`.
pub const CREATE_IMAGE: u8 = 4;
/// Packet type of `UpdateImageV3` (custom offsets and strides).
pub const UPDATE_IMAGE_V3: u8 = 6;

/// Most floats of pixel data in one update packet (768 KiB of data).
pub const STRIP_FLOATS: usize = 3 * 65536;

/// A packet under construction: the length is patched in when it is finished.
struct Packet(Vec<u8>);

impl Packet {
    fn new(kind: u8) -> Packet {
        let mut v = Vec::with_capacity(64);
        v.extend_from_slice(&0u32.to_le_bytes());
        v.push(kind);
        Packet(v)
    }
    fn bool(&mut self, b: bool) -> &mut Self {
        self.0.push(b as u8);
        self
    }
    fn str(&mut self, s: &str) -> &mut Self {
        // a NUL inside the name would end it early on tev's side
        self.0.extend(s.bytes().filter(|&b| b != 0));
        self.0.push(0);
        self
    }
    fn i32(&mut self, x: i32) -> &mut Self {
        self.0.extend_from_slice(&x.to_le_bytes());
        self
    }
    fn i64(&mut self, x: i64) -> &mut Self {
        self.0.extend_from_slice(&x.to_le_bytes());
        self
    }
    fn finish(mut self) -> Vec<u8> {
        let n = self.0.len() as u32;
        self.0[..4].copy_from_slice(&n.to_le_bytes());
        self.0
    }
}

/// The channel names of an image with `layers` (the image first as `R`, `G`, `B`; then each
/// named layer as `name.R`, `name.G`, `name.B`, as in the EXR files Caustica writes).
pub fn channel_names(layers: &[&str]) -> Vec<String> {
    let mut names = Vec::with_capacity(3 * layers.len().max(1));
    for (i, l) in layers.iter().enumerate() {
        for c in ["R", "G", "B"] {
            names.push(if i == 0 { c.to_string() } else { format!("{l}.{c}") });
        }
    }
    names
}

/// A `CreateImage` packet for an image `width × height` with `channels`.
pub fn create_image_packet(name: &str, width: u32, height: u32, channels: &[String], grab_focus: bool) -> Vec<u8> {
    let mut p = Packet::new(CREATE_IMAGE);
    p.bool(grab_focus).str(name).i32(width as i32).i32(height as i32).i32(channels.len() as i32);
    for c in channels {
        p.str(c);
    }
    p.finish()
}

/// `UpdateImageV3` packets that write `layers` (equally sized images, RGB each, in the order of
/// [`channel_names`]) in strips of whole rows. Cost: one copy of the pixels.
pub fn update_image_packets(name: &str, layers: &[&Image], channels: &[String]) -> Vec<Vec<u8>> {
    let Some(first) = layers.first() else { return Vec::new() };
    let (w, h) = (first.width as usize, first.height as usize);
    let per_pixel = 3 * layers.len();
    let rows = (STRIP_FLOATS / (per_pixel * w.max(1))).max(1);
    let mut packets = Vec::with_capacity(h.div_ceil(rows));
    let mut y0 = 0;
    while y0 < h {
        let y1 = (y0 + rows).min(h);
        let mut p = Packet::new(UPDATE_IMAGE_V3);
        p.bool(false).str(name).i32(channels.len() as i32);
        for c in channels {
            p.str(c);
        }
        p.i32(0).i32(y0 as i32).i32(w as i32).i32((y1 - y0) as i32);
        // pixel-interleaved: every channel of a pixel together, layer after layer
        for c in 0..per_pixel {
            p.i64(c as i64);
        }
        for _ in 0..per_pixel {
            p.i64(per_pixel as i64);
        }
        p.0.reserve((y1 - y0) * w * per_pixel * 4);
        for i in y0 * w..y1 * w {
            for l in layers {
                for v in l.pixels[i].to_array() {
                    p.0.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        packets.push(p.finish());
        y0 = y1;
    }
    packets
}

/// A connection to a tev instance showing one image.
pub struct TevClient {
    stream: TcpStream,
    name: String,
    channels: Vec<String>,
    size: (u32, u32),
}

impl TevClient {
    /// Connects to tev at `addr` (`HOST:PORT`) within `timeout` and opens an image `name` of
    /// `width × height` with the layers `layers` (the image first; see [`channel_names`]).
    pub fn connect(
        addr: &str,
        timeout: Duration,
        name: &str,
        (width, height): (u32, u32),
        layers: &[&str],
    ) -> io::Result<TevClient> {
        let mut last = io::Error::new(io::ErrorKind::NotFound, format!("'{addr}' names no address"));
        for a in addr.to_socket_addrs()? {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(stream) => {
                    // a viewer that stops reading must not stall the render for long
                    stream.set_write_timeout(Some(Duration::from_secs(10)))?;
                    let _ = stream.set_nodelay(true);
                    let channels = channel_names(layers);
                    let mut c = TevClient { stream, name: name.to_string(), channels, size: (width, height) };
                    let p = create_image_packet(&c.name, width, height, &c.channels, true);
                    c.stream.write_all(&p)?;
                    return Ok(c);
                }
                Err(e) => last = e,
            }
        }
        Err(last)
    }

    /// Sends the whole image (`layers`, as many as given at connection, of the size given
    /// there). Cost: the image's size in bytes over the socket.
    pub fn update(&mut self, layers: &[&Image]) -> io::Result<()> {
        if layers.len() * 3 != self.channels.len() || layers.iter().any(|l| (l.width, l.height) != self.size) {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, "layers differ from the image opened in tev"));
        }
        for p in update_image_packets(&self.name, layers, &self.channels) {
            self.stream.write_all(&p)?;
        }
        self.stream.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    #[test]
    fn packets_carry_their_length_and_fields() {
        let ch = channel_names(&["rgb", "direct"]);
        assert_eq!(ch, ["R", "G", "B", "direct.R", "direct.G", "direct.B"]);
        let p = create_image_packet("a", 3, 2, &ch[..3], true);
        assert_eq!(u32::from_le_bytes(p[..4].try_into().unwrap()) as usize, p.len());
        assert_eq!(&p[4..8], &[CREATE_IMAGE, 1, b'a', 0]);
        assert_eq!(i32::from_le_bytes(p[8..12].try_into().unwrap()), 3);
        assert_eq!(i32::from_le_bytes(p[12..16].try_into().unwrap()), 2);
        assert_eq!(i32::from_le_bytes(p[16..20].try_into().unwrap()), 3);
        assert_eq!(&p[20..], b"R\0G\0B\0");
    }

    #[test]
    fn updates_are_strips_of_whole_rows_covering_the_image() {
        let w = 1000u32;
        let h = 300u32;
        let img = Image { width: w, height: h, pixels: vec![Rgb::new(1.0, 2.0, 3.0); (w * h) as usize] };
        let ch = channel_names(&["rgb"]);
        let packets = update_image_packets("x", &[&img], &ch);
        assert!(packets.len() > 1);
        let mut rows = 0;
        for p in &packets {
            assert_eq!(u32::from_le_bytes(p[..4].try_into().unwrap()) as usize, p.len());
            assert!(p.len() < 1 << 20);
            // header: len, type, focus, "x\0", n, "R\0G\0B\0", x, y, w, h, 3 offsets, 3 strides
            let at = 4 + 1 + 1 + 2 + 4 + 6;
            let y = i32::from_le_bytes(p[at + 4..at + 8].try_into().unwrap());
            let ph = i32::from_le_bytes(p[at + 12..at + 16].try_into().unwrap());
            assert_eq!(y, rows);
            rows += ph;
            let data = at + 16 + 48;
            assert_eq!(p.len() - data, (ph as usize) * w as usize * 12);
        }
        assert_eq!(rows, h as i32);
    }
}
