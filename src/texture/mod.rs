//! Spatially varying parameters: constants, bitmaps, checkerboards and mesh attributes, looked
//! up at a [`TexPoint`] (texture coordinates, and the triangle for mesh attributes). Evaluation
//! is O(1) (a bilinear lookup at most).

mod attribute;
mod bitmap;

pub use attribute::{AttributeTexture, BoundAttribute, MeshAttribute};
pub use bitmap::{Bitmap, FilterType, WrapMode};

use std::sync::Arc;

use crate::math::{Mat3, Rgb, Vec2, Vec3};
use crate::spectral::colour::{self, SpectrumKind};
use crate::spectral::spectrum::Spectrum;
use crate::spectral::upsample::ScaledSpectrum;
use crate::spectral::wavelengths::Wavelengths;

/// Where a texture is looked up: the surface's texture coordinates, and for mesh attributes
/// the shape, its triangle and the barycentrics there, a bump map's normal, and in spectral
/// transport the path's wavelengths. Memory: 48 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexPoint {
    /// Texture coordinates.
    pub st: Vec2,
    /// Index of the shape in the scene ([`TexPoint::NO_SHAPE`] for points off any mesh).
    pub shape: u32,
    /// Triangle within the mesh.
    pub prim: u32,
    /// Barycentrics `(b1, b2)` in the triangle.
    pub bary: Vec2,
    /// The bump-mapped normal in the shading frame (`+z` where the surface has no bump map),
    /// set where the hit is completed, since only there are the surface's tangents known.
    pub normal: Vec3,
    /// The wavelengths colours are looked up at ([`Wavelengths::RGB`]: none, colours as
    /// they are), set by spectral integrators where a path reaches the point.
    pub wavelengths: Wavelengths,
}

impl TexPoint {
    /// The `shape` of a point that is not on a scene shape.
    pub const NO_SHAPE: u32 = u32::MAX;
    /// Texture coordinates `(0, 0)` off any shape.
    pub const ZERO: TexPoint = TexPoint {
        st: Vec2::ZERO,
        shape: TexPoint::NO_SHAPE,
        prim: 0,
        bary: Vec2::ZERO,
        normal: Vec3::Z,
        wavelengths: Wavelengths::RGB,
    };

    /// Texture coordinates `st` off any shape, looked up at the wavelengths `wl` (the points
    /// lights read their textures at).
    #[inline]
    pub fn at(st: Vec2, wl: Wavelengths) -> TexPoint {
        TexPoint { st, wavelengths: wl, ..TexPoint::ZERO }
    }
}

impl From<Vec2> for TexPoint {
    /// Texture coordinates alone (mesh attributes read black there).
    fn from(st: Vec2) -> TexPoint {
        TexPoint { st, ..TexPoint::ZERO }
    }
}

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
    /// A mesh's per-vertex or per-face attribute (Mitsuba's `mesh_attribute`).
    MeshAttribute(Arc<AttributeTexture>),
    /// A colour of a scene loaded for spectral transport.
    Spectral(Box<SpectralTexture>),
}

/// A colour parameter in spectral transport: looked up at a point that carries wavelengths,
/// it gives the values of its colour's smooth spectrum there (one per channel); at a point
/// without them (denoising guides, RGB queries) its colour. Scalar lookups
/// ([`Texture::eval_1`]) and statistics see the colour.
#[derive(Clone, Debug)]
pub struct SpectralTexture {
    /// The colour.
    pub texture: Texture,
    /// How the colour becomes a spectrum where it is looked up per point.
    pub kind: SpectrumKind,
    /// True for light (an emitter's radiance or irradiance): the spectra are times D65, so
    /// that the colour keeps its colour as light.
    pub light: bool,
    /// The constant's spectrum: fitted once, or the scene's own.
    constant: Option<Spectrum>,
}

impl SpectralTexture {
    /// `texture` converted as `kind`. Cost: one fit for a constant.
    pub fn new(texture: Texture, kind: SpectrumKind) -> SpectralTexture {
        let constant = texture.constant().map(|c| Spectrum::Fitted(colour::fitted(c, kind)));
        SpectralTexture { texture, kind, light: false, constant }
    }

    /// `texture` as light: converted as `kind`, times D65. Cost: one fit for a constant.
    pub fn light(texture: Texture, kind: SpectrumKind) -> SpectralTexture {
        let constant = texture
            .constant()
            .map(|c| Spectrum::Fitted(ScaledSpectrum { illuminant: true, ..colour::fitted(c, kind) }));
        SpectralTexture { texture, kind, light: true, constant }
    }

    /// The constant colour `texture` with its spectrum given (a scene's `<spectrum>`).
    pub fn with_spectrum(texture: Texture, kind: SpectrumKind, spectrum: Spectrum) -> SpectralTexture {
        SpectralTexture { texture, kind, light: false, constant: Some(spectrum) }
    }

    /// The values at `uv`'s wavelengths, or the colour without them. A bitmap's texels are
    /// converted to spectra one by one and their values filtered, as Mitsuba 3's spectral
    /// variants do (the spectrum of a blend of colours is not the blend of their spectra);
    /// other textures' colours are converted where they are looked up.
    #[inline]
    fn eval(&self, uv: TexPoint) -> Rgb {
        let Some(lambda) = uv.wavelengths.get() else { return self.texture.eval(uv) };
        let convert = |c: Rgb| {
            colour::at(&ScaledSpectrum { illuminant: self.light, ..colour::interpolated(c, self.kind) }, lambda)
        };
        match (&self.constant, &self.texture) {
            (Some(s), _) => s.at(lambda),
            (None, Texture::Bitmap { image, to_uv }) => {
                image.filter_with(apply(to_uv, uv.st), || convert(image.mean()), |i| convert(image.texels[i]))
            }
            (None, t) => convert(t.eval(uv)),
        }
    }
}

impl Texture {
    /// The texture's value at `uv` (its texture coordinates, or its triangle for a mesh
    /// attribute). A constant's value is read in line (most BSDF parameters are constants,
    /// looked up several times a bounce); the other kinds are one call.
    #[inline(always)]
    pub fn eval(&self, uv: TexPoint) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            t => t.eval_varying(uv),
        }
    }

    /// [`Texture::eval`] of the kinds that vary (recursive through `Scaled`, so never inlined
    /// whole).
    #[inline(never)]
    fn eval_varying(&self, uv: TexPoint) -> Rgb {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap { image, to_uv } => image.eval(apply(to_uv, uv.st)),
            Texture::MeshAttribute(a) => a.eval(&uv),
            Texture::Checkerboard { color0, color1, to_uv } => {
                let p = apply(to_uv, uv.st);
                // Mitsuba: color0 where both or neither of the coordinates' fractions pass 0.5
                let fx = p.x - p.x.floor();
                let fy = p.y - p.y.floor();
                if (fx > 0.5) == (fy > 0.5) { *color0 } else { *color1 }
            }
            Texture::Scaled { texture, scale } => texture.eval(uv) * *scale,
            Texture::Spectral(s) => s.eval(uv),
        }
    }

    /// The texture as a scalar (Mitsuba's `eval_1`, used by `mask` opacities and `blendbsdf`
    /// weights): the luminance of [`Texture::eval`], except that a checkerboard's scalar lookup
    /// gives `color0` where the colour lookup gives `color1` and back, as Mitsuba 3's does.
    /// Cost: one lookup.
    #[inline]
    pub fn eval_1(&self, uv: TexPoint) -> f32 {
        match self {
            Texture::MeshAttribute(a) => a.eval_1(&uv),
            Texture::Checkerboard { color0, color1, to_uv } => {
                let p = apply(to_uv, uv.st);
                let fx = p.x - p.x.floor();
                let fy = p.y - p.y.floor();
                if (fx > 0.5) != (fy > 0.5) { color0.luminance() } else { color1.luminance() }
            }
            Texture::Scaled { texture, scale } => texture.eval_1(uv) * *scale,
            Texture::Spectral(s) => s.texture.eval_1(uv),
            t => t.eval(uv).luminance(),
        }
    }

    /// Gradient of [`Texture::eval_1`] with respect to the texture coordinates (Mitsuba's
    /// `eval_1_grad`): a bilinear bitmap's derivative through `to_uv`, zero for the rest
    /// (constants, checkerboards and nearest-filtered bitmaps are piecewise constant).
    /// Cost: four texel reads at most.
    pub fn eval_1_grad(&self, uv: TexPoint) -> Vec2 {
        match self {
            Texture::Bitmap { image, to_uv } => {
                let g = image.eval_1_grad(apply(to_uv, uv.st));
                let (a, b) = (to_uv.x_axis, to_uv.y_axis);
                Vec2::new(a.x * g.x + a.y * g.y, b.x * g.x + b.y * g.y)
            }
            Texture::Scaled { texture, scale } => texture.eval_1_grad(uv) * *scale,
            Texture::Spectral(s) => s.texture.eval_1_grad(uv),
            _ => Vec2::ZERO,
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
            Texture::MeshAttribute(a) => a.mean(),
            Texture::Spectral(s) => s.texture.mean(),
        }
    }

    /// Largest value any channel takes anywhere.
    pub fn max_value(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.max_channel(),
            Texture::Bitmap { image, .. } => image.max_value(),
            Texture::Checkerboard { color0, color1, .. } => color0.max_channel().max(color1.max_channel()),
            Texture::Scaled { texture, scale } => texture.max_value() * *scale,
            Texture::MeshAttribute(a) => a.max_value(),
            Texture::Spectral(s) => s.texture.max_value(),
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
        assert_eq!(t.eval(Vec2::new(0.25, 0.25).into()), Rgb::splat(0.4));
        assert_eq!(t.eval(Vec2::new(0.75, 0.25).into()), Rgb::splat(0.2));
        assert_eq!(t.eval(Vec2::new(0.75, 0.75).into()), Rgb::splat(0.4));
        assert_eq!(t.mean(), Rgb::splat(0.3));
    }

    /// In spectral transport a bilinear bitmap blends its texels' spectra, not the spectrum of
    /// their blended colour: halfway between a red and a blue texel the value at each
    /// wavelength is the mean of theirs (and, on these saturated colours, far from the blend's
    /// own spectrum); on a texel's centre it is that texel's. Nearest filtering reads one.
    #[test]
    fn spectral_bitmaps_blend_their_texels_spectra() {
        let (red, blue) = (Rgb::new(0.8, 0.05, 0.05), Rgb::new(0.05, 0.05, 0.8));
        let bitmap = |filter| Arc::new(Bitmap::new(2, 1, vec![red, blue], filter, WrapMode::Clamp).unwrap());
        let texture = |filter| {
            let t = Texture::Bitmap { image: bitmap(filter), to_uv: Mat3::IDENTITY };
            Texture::Spectral(Box::new(SpectralTexture::new(t, SpectrumKind::Reflectance)))
        };
        let lambda = [450.0, 530.0, 610.0];
        let at = |t: &Texture, u: f32| {
            let mut p = TexPoint::from(Vec2::new(u, 0.5));
            p.wavelengths = Wavelengths::new(lambda);
            t.eval(p)
        };
        let spectrum = |c: Rgb| colour::at(&colour::interpolated(c, SpectrumKind::Reflectance), &lambda);
        let diff = |a: Rgb, b: Rgb| (a - b).to_array().iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let bilinear = texture(FilterType::Bilinear);
        let mid = at(&bilinear, 0.5);
        let blend = (spectrum(red) + spectrum(blue)) * 0.5;
        assert!(diff(mid, blend) < 1e-6, "{mid:?} vs {blend:?}");
        let of_blend = spectrum((red + blue) * 0.5);
        assert!(diff(mid, of_blend) > 0.02, "{mid:?} vs {of_blend:?}");
        assert!(diff(at(&bilinear, 0.25), spectrum(red)) < 1e-6);
        let nearest = texture(FilterType::Nearest);
        assert!(diff(at(&nearest, 0.6), spectrum(blue)) < 1e-6);
        // without wavelengths the texture is its colour
        assert_eq!(bilinear.eval(Vec2::new(0.5, 0.5).into()), (red + blue) * 0.5);
    }
}
