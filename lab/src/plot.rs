//! Small SVG charts for the reports, so a plot needs no plotting stack.

/// A grouped bar chart: one group per category, one bar per series.
pub fn grouped_bars(title: &str, unit: &str, categories: &[String], series: &[(String, Vec<f64>)]) -> String {
    let (width, height, left, bottom, top) = (720.0, 360.0, 60.0, 70.0, 40.0);
    let colours = ["#3366cc", "#dc3912", "#ff9900", "#109618", "#990099", "#0099c6"];
    let max = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.1;
    let plot_w = width - left - 20.0;
    let plot_h = height - bottom - top;
    let group_w = plot_w / categories.len().max(1) as f64;
    let bar_w = group_w * 0.8 / series.len().max(1) as f64;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">{title}</text>\n",
        width / 2.0
    );
    for tick in 0..=4 {
        let value = max * tick as f64 / 4.0;
        let y = top + plot_h - plot_h * tick as f64 / 4.0;
        svg += &format!(
            "<line x1=\"{left}\" x2=\"{}\" y1=\"{y:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\
             <text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{value:.1}</text>\n",
            width - 20.0,
            left - 5.0,
            y + 4.0
        );
    }
    svg += &format!(
        "<text x=\"14\" y=\"{:.1}\" transform=\"rotate(-90 14 {:.1})\" text-anchor=\"middle\">{unit}</text>\n",
        top + plot_h / 2.0,
        top + plot_h / 2.0
    );
    for (c, category) in categories.iter().enumerate() {
        let x0 = left + group_w * c as f64 + group_w * 0.1;
        for (s, (_, values)) in series.iter().enumerate() {
            let value = values.get(c).copied().unwrap_or(f64::NAN);
            if !value.is_finite() {
                continue;
            }
            let h = plot_h * value / max;
            svg += &format!(
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{h:.1}\" fill=\"{}\"/>\n",
                x0 + bar_w * s as f64,
                top + plot_h - h,
                bar_w * 0.95,
                colours[s % colours.len()]
            );
        }
        svg += &format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{category}</text>\n",
            x0 + group_w * 0.4,
            top + plot_h + 18.0
        );
    }
    for (s, (name, _)) in series.iter().enumerate() {
        let x = left + 150.0 * s as f64;
        let y = height - 20.0;
        svg += &format!(
            "<rect x=\"{x}\" y=\"{:.1}\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{}\" y=\"{y}\">{name}</text>\n",
            y - 10.0,
            colours[s % colours.len()],
            x + 16.0
        );
    }
    svg + "</svg>\n"
}
