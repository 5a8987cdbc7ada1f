//! Development overview: all 12 members of each class at (light 45°, view 0°) and
//! (light 75°, view 45°), one PNG per class: `members OUT_DIR [SIZE] [CLASS…]`.
use btf_core::{Direction, NoProgress, Sampling};
use btf_synth::*;
use image::{Rgb, RgbImage};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or("/tmp/members".into()));
    let size: usize = args.next().map(|s| s.parse().unwrap()).unwrap_or(48);
    let classes: Vec<Class> = {
        let v: Vec<Class> = args.map(|a| Class::from_id(&a).unwrap()).collect();
        if v.is_empty() { Class::ALL.to_vec() } else { v }
    };
    std::fs::create_dir_all(&dir).unwrap();
    let lights = Sampling::new(
        "l",
        vec![Direction::from_degrees(45.0, 0.0), Direction::from_degrees(75.0, 0.0)],
    );
    let views = Sampling::new(
        "v",
        vec![Direction::from_degrees(0.0, 0.0), Direction::from_degrees(45.0, 90.0)],
    );
    let pairs = [(0usize, 0usize), (1, 1), (0, 1)];
    for class in classes {
        let gap = 4;
        let mut img = RgbImage::from_pixel(
            (12 * (size + gap)) as u32,
            (pairs.len() * (size + gap)) as u32,
            Rgb([20, 20, 20]),
        );
        for i in 1..=12 {
            let btf = generate(
                &MaterialSpec::new(class, i, size),
                &lights,
                &views,
                &SynthOptions::default(),
                &NoProgress,
            )
            .unwrap();
            let mut vals: Vec<f32> = btf.data().to_vec();
            vals.sort_by(f32::total_cmp);
            let key = vals[vals.len() / 2].max(1e-4);
            for (r, &(l, v)) in pairs.iter().enumerate() {
                for y in 0..size {
                    for x in 0..size {
                        let px: [u8; 3] = std::array::from_fn(|c| {
                            let t = 0.4 * btf.value(c, x, y, l, v) / key;
                            let t = t / (1.0 + t);
                            (t.powf(1.0 / 2.2) * 255.0) as u8
                        });
                        img.put_pixel(
                            ((i - 1) * (size + gap) + x) as u32,
                            (r * (size + gap) + y) as u32,
                            Rgb(px),
                        );
                    }
                }
            }
        }
        img.save(dir.join(format!("{}.png", class.id()))).unwrap();
    }
}
