//! Colour conversions, in one place: the sRGB transfer function both ways
//! (IEC 61966-2-1). Pure arithmetic at the bottom of the layers, so the raster pass's
//! texture decoding and the PNG writer use the same definition.

/// The sRGB transfer function (encoding) for linear x in [0, 1].
pub fn srgb_oetf(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Its inverse (decoding): sRGB-encoded c in [0, 1] → linear.
pub fn srgb_eotf(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
