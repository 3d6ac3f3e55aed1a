//! Spatially varying parameters: constants, bitmaps and checkerboards, looked up by texture
//! coordinates. Evaluation is O(1) (a bilinear lookup at most).

mod bitmap;

pub use bitmap::{Bitmap, FilterType, WrapMode};

use std::sync::Arc;

use crate::math::{Mat3, Rgb, Vec2, Vec3};

/// A colour-valued texture.
#[derive(Clone, Debug)]
pub enum Texture {
    Constant(Rgb),
    Bitmap {
        image: Arc<Bitmap>,
        to_uv: Mat3,
    },
    Checkerboard {
        color0: Rgb,
        color1: Rgb,
        to_uv: Mat3,
    },
    /// Another texture times a factor (Mitsuba 0.6's area-emitter `scale` on a texture).
    Scaled {
        texture: Box<Texture>,
        scale: f32,
    },
}

impl Texture {
    /// The texture's value at texture coordinates `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap { image, to_uv } => image.eval(apply(to_uv, uv)),
            Texture::Checkerboard { color0, color1, to_uv } => {
                let p = apply(to_uv, uv);
                // Mitsuba: color0 where both or neither of the coordinates' fractions pass 0.5
                let fx = p.x - p.x.floor();
                let fy = p.y - p.y.floor();
                if (fx > 0.5) == (fy > 0.5) { *color0 } else { *color1 }
            }
            Texture::Scaled { texture, scale } => texture.eval(uv) * *scale,
        }
    }

    /// The texture as a scalar (Mitsuba's `eval_1`, used by `mask` opacities and `blendbsdf`
    /// weights): the luminance of [`Texture::eval`], except that a checkerboard's scalar lookup
    /// gives `color0` where the colour lookup gives `color1` and back, as Mitsuba 3's does.
    /// Cost: one lookup.
    #[inline]
    pub fn eval_1(&self, uv: Vec2) -> f32 {
        match self {
            Texture::Checkerboard { color0, color1, to_uv } => {
                let p = apply(to_uv, uv);
                let fx = p.x - p.x.floor();
                let fy = p.y - p.y.floor();
                if (fx > 0.5) != (fy > 0.5) { color0.luminance() } else { color1.luminance() }
            }
            Texture::Scaled { texture, scale } => texture.eval_1(uv) * *scale,
            t => t.eval(uv).luminance(),
        }
    }

    /// This texture times `scale` (folded into constants and checkerboards).
    pub fn scaled(self, scale: f32) -> Texture {
        match self {
            Texture::Constant(c) => Texture::Constant(c * scale),
            Texture::Checkerboard { color0, color1, to_uv } => {
                Texture::Checkerboard { color0: color0 * scale, color1: color1 * scale, to_uv }
            }
            Texture::Scaled { texture, scale: s } => Texture::Scaled { texture, scale: s * scale },
            t => Texture::Scaled { texture: Box::new(t), scale },
        }
    }

    /// Average value over the texture (for sampling weights and light power).
    pub fn mean(&self) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap { image, .. } => image.mean(),
            Texture::Checkerboard { color0, color1, .. } => (*color0 + *color1) * 0.5,
            Texture::Scaled { texture, scale } => texture.mean() * *scale,
        }
    }

    /// Largest value any channel takes anywhere.
    pub fn max_value(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.max_channel(),
            Texture::Bitmap { image, .. } => image.max_value(),
            Texture::Checkerboard { color0, color1, .. } => color0.max_channel().max(color1.max_channel()),
            Texture::Scaled { texture, scale } => texture.max_value() * *scale,
        }
    }

    /// True when the texture is a constant.
    pub fn constant(&self) -> Option<Rgb> {
        match self {
            Texture::Constant(c) => Some(*c),
            _ => None,
        }
    }
}

impl From<Rgb> for Texture {
    fn from(c: Rgb) -> Self {
        Texture::Constant(c)
    }
}

#[inline]
fn apply(m: &Mat3, uv: Vec2) -> Vec2 {
    let p = *m * Vec3::new(uv.x, uv.y, 1.0);
    Vec2::new(p.x, p.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkerboard_alternates() {
        let t = Texture::Checkerboard { color0: Rgb::splat(0.4), color1: Rgb::splat(0.2), to_uv: Mat3::IDENTITY };
        assert_eq!(t.eval(Vec2::new(0.25, 0.25)), Rgb::splat(0.4));
        assert_eq!(t.eval(Vec2::new(0.75, 0.25)), Rgb::splat(0.2));
        assert_eq!(t.eval(Vec2::new(0.75, 0.75)), Rgb::splat(0.4));
        assert_eq!(t.mean(), Rgb::splat(0.3));
    }
}
