//! Colours every robot draws with: one palette for plotted series (matplotlib's "tab10" and
//! lighter shades of it for desired or reference values), greys, and the colour map of a cable
//! by its tension.

/// Packs an RGB colour with full opacity.
pub const fn rgb(r: u8, g: u8, b: u8) -> u32 {
    ((r as u32) << 24) | ((g as u32) << 16) | ((b as u32) << 8) | 0xff
}

/// Blue of the series palette.
pub const BLUE: u32 = rgb(31, 119, 180);
/// Orange of the series palette.
pub const ORANGE: u32 = rgb(255, 127, 14);
/// Green of the series palette.
pub const GREEN: u32 = rgb(44, 160, 44);
/// Red of the series palette.
pub const RED: u32 = rgb(214, 39, 40);
/// Purple of the series palette.
pub const PURPLE: u32 = rgb(148, 103, 189);
/// Brown of the series palette.
pub const BROWN: u32 = rgb(140, 86, 75);
/// Pink of the series palette.
pub const PINK: u32 = rgb(227, 119, 194);
/// Grey of the series palette.
pub const GREY: u32 = rgb(150, 150, 150);
/// A darker grey.
pub const DARK_GREY: u32 = rgb(90, 90, 90);
/// Near-black, for joints.
pub const INK: u32 = rgb(20, 20, 20);

/// The series palette, in order.
pub const SERIES: [u32; 7] = [BLUE, ORANGE, GREEN, RED, PURPLE, BROWN, PINK];

/// Lighter shades of [`SERIES`], for the desired or reference value beside an actual one.
pub const LIGHT: [u32; 7] = [
    rgb(120, 170, 220),
    rgb(255, 190, 130),
    rgb(140, 210, 140),
    rgb(240, 130, 130),
    rgb(200, 170, 230),
    rgb(196, 156, 148),
    rgb(247, 182, 210),
];

/// Series colour `i` (cycling).
pub fn series(i: usize) -> u32 {
    SERIES[i % SERIES.len()]
}

/// The lighter shade of series colour `i` (cycling).
pub fn light(i: usize) -> u32 {
    LIGHT[i % LIGHT.len()]
}

/// Colour and line radius (m) of a cable by its tension `f` between `f_low` (grey and thin:
/// pre-tension, or slack) and `f_high` (red and thick: capacity), through orange.
pub fn tension(f: f64, f_low: f64, f_high: f64) -> (u32, f32) {
    let x = ((f - f_low) / (f_high - f_low).max(1e-9)).clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| (a + (b - a) * u).round() as u8;
    let color = if x < 0.5 {
        let u = x / 0.5;
        rgb(
            lerp(170.0, 255.0, u),
            lerp(170.0, 140.0, u),
            lerp(170.0, 0.0, u),
        )
    } else {
        let u = (x - 0.5) / 0.5;
        rgb(lerp(255.0, 200.0, u), lerp(140.0, 0.0, u), 0)
    };
    (color, (0.004 + 0.016 * x) as f32)
}
