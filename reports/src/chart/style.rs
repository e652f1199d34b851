//! How a series looks: its colour, width and dash. A run's figures give every controller one
//! colour (by its position in the scenario), the same in every figure, and draw the reference in
//! black, dashed and thicker, on top of the controllers' lines.

use plotters::style::RGBColor;

/// A series' look.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Red, green, blue.
    pub rgb: (u8, u8, u8),
    /// Stroke width, pixels.
    pub width_px: u32,
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// The Okabe-Ito palette (distinguishable with the common colour-vision deficiencies), without
/// its black, which is the reference's.
const PALETTE: [(u8, u8, u8); 7] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
    (120, 94, 60),
];

/// The reference yr: black, dashed, 2 px.
pub const REFERENCE: Style = Style {
    rgb: (0, 0, 0),
    width_px: 2,
    dashed: true,
};

/// A gate or threshold line: red, dashed, 2 px.
pub const GATE: Style = Style {
    rgb: (200, 0, 0),
    width_px: 2,
    dashed: true,
};

/// The fill of shaded spans (saturation, flagged windows): orange, drawn at the share of the
/// time they cover.
pub const SHADE_RGB: (u8, u8, u8) = (250, 180, 80);

/// The style of the series at `index` (a controller's position in its scenario): solid, 1 px,
/// the palette's colour; after seven the colours repeat.
pub fn of_index(index: usize) -> Style {
    Style {
        rgb: PALETTE[index % PALETTE.len()],
        width_px: 1,
        dashed: false,
    }
}

impl Style {
    /// The colour as plotters takes it.
    pub fn colour(&self) -> RGBColor {
        RGBColor(self.rgb.0, self.rgb.1, self.rgb.2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_controller_colour_is_the_references_or_a_neighbours() {
        for i in 0..PALETTE.len() {
            assert_ne!(of_index(i).rgb, REFERENCE.rgb);
            assert_ne!(of_index(i).rgb, of_index(i + 1).rgb);
        }
        assert_eq!(of_index(2), of_index(2 + PALETTE.len()));
    }
}
