//! The `.csd` reader reads every number exactly as `str::parse::<f64>`
//! does: seeded files whose numbers are awkward (subnormals, 1e-300, the
//! 1e30 limits, negative zero, long mantissas, ties at 2^53, 300-digit
//! integers, `E` and `e+007` exponents) are read, and the scene must be,
//! bit for bit, the one built from `str::parse` of the same text.

use portray_core::csd::read_csd;
use portray_core::geometry::{Affine3, Bounds3, Vector3};
use portray_core::scene::limits::separated;
use portray_core::scene::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Light, LightKind, Material, Primitive, Scene,
    Shape, Transparency,
};

mod common;
use common::Random;

fn parse(text: &str) -> f64 {
    text.parse().expect("the test writes numbers std reads")
}

/// `value` written so that it reads back to the same double, in one of
/// several spellings.
fn spell_exact(random: &mut Random, value: f64) -> String {
    match random.next() % 7 {
        0 => format!("{value}"),
        1 => format!("{value:e}"),
        2 => format!("{value:E}"),
        3 => {
            // An explicit sign and leading zeros in the exponent.
            let text = format!("{value:e}");
            let (mantissa, exponent) = text.split_once('e').expect("exponent form");
            match exponent.strip_prefix('-') {
                Some(digits) => format!("{mantissa}e-00{digits}"),
                None => format!("{mantissa}e+0{exponent}"),
            }
        }
        4 => format!("{value:.25e}"),
        5 => {
            let text = format!("{value}");
            if text.contains('.') {
                format!("{text}000000000000")
            } else {
                format!("{text}.0000")
            }
        }
        _ => format!("{value:.17e}"),
    }
}

/// `value` or a number within about 1e-11 of it relatively, spelled
/// awkwardly (digits past the double's precision).
fn spell_near(random: &mut Random, value: f64) -> String {
    if random.next() % 3 == 0 {
        let text = format!("{value:.16e}");
        let (mantissa, exponent) = text.split_once('e').expect("exponent form");
        format!(
            "{mantissa}{:010}e{exponent}",
            random.next() % 10_000_000_000
        )
    } else {
        spell_exact(random, value)
    }
}

fn digits(random: &mut Random, most: u64) -> String {
    let count = 1 + random.next() % most;
    (0..count)
        .map(|_| char::from(b'0' + (random.next() % 10) as u8))
        .collect()
}

/// An awkward number of at most `largest` in magnitude, negative only
/// where `signed`, zero only where not `positive`.
fn awkward(random: &mut Random, largest: f64, signed: bool, positive: bool) -> String {
    loop {
        let text = match random.next() % 9 {
            0 => ["0", "-0", "0.0e0", "-0.000", "0e-400"][(random.next() % 5) as usize].to_string(),
            1 => {
                let subnormal = f64::from_bits(1 + random.next() % ((1 << 52) - 1));
                spell_exact(random, subnormal)
            }
            2 => format!("{}e-{}", digits(random, 17), 290 + random.next() % 40),
            3 => [
                "1e30",
                "1000000000000000000000000000000",
                "1e-30",
                "9.999999999999999e29",
                "1.0000000000000001e30",
                "0.000000000000000000000000000001",
                "9007199254740993",
                "9007199254740992",
                "18014398509481985",
                "4.9e-324",
                "2.4703282292062327e-324",
                "2.2250738585072011e-308",
                "0.1000000000000000055511151231257827",
            ][(random.next() % 13) as usize]
                .to_string(),
            4 => {
                let value = f64::from_bits(random.next());
                spell_exact(random, value)
            }
            5 => format!("{}.{}", digits(random, 25), digits(random, 30)),
            6 => format!(
                "{}.{}e{}{}",
                digits(random, 3),
                digits(random, 40),
                ["", "+", "-"][(random.next() % 3) as usize],
                random.next() % 40
            ),
            7 => format!("{}", random.next() >> (random.next() % 64)),
            _ => {
                let value = random.log_range(1e-12, 1e12);
                spell_exact(random, value)
            }
        };
        let value = parse(&text);
        let fits = value.is_finite() && value.abs() <= largest;
        if fits && (!positive || value > 0.0) {
            if signed && random.next() % 2 == 0 && !text.starts_with('-') {
                return format!("-{text}");
            }
            if !signed && text.starts_with('-') && value != 0.0 {
                continue;
            }
            return text;
        }
    }
}

/// Writes fields on a line and gives their values as std reads them.
struct Line {
    text: String,
    values: Vec<f64>,
}

impl Line {
    fn new(head: &str) -> Line {
        Line {
            text: head.to_string(),
            values: Vec::new(),
        }
    }

    fn push(&mut self, text: &str) -> f64 {
        // Fields apart by spaces or tabs, one or more.
        self.text
            .push_str([" ", "\t", "  ", " \t "][(self.values.len() * 7) % 4]);
        self.text.push_str(text);
        let value = parse(text);
        self.values.push(value);
        value
    }

    fn vector(&self, at: usize) -> Vector3 {
        Vector3::new(self.values[at], self.values[at + 1], self.values[at + 2])
    }
}

fn push_box(random: &mut Random, line: &mut Line, bounds: &Bounds3, exact: bool) -> Bounds3 {
    let start = line.values.len();
    if bounds.is_empty() {
        let spelling = if random.next() % 2 == 0 {
            "inf inf inf -inf -inf -inf"
        } else {
            "1 0 0 0 0 0"
        };
        for field in spelling.split(' ') {
            if field.ends_with("inf") {
                line.text.push(' ');
                line.text.push_str(field);
                line.values.push(if field.starts_with('-') {
                    f64::NEG_INFINITY
                } else {
                    f64::INFINITY
                });
            } else {
                line.push(field);
            }
        }
        return Bounds3::EMPTY;
    }
    // Enlarged a little, as a hand edit may; or exactly as it is.
    let margin = if exact {
        0.0
    } else {
        1e-6 * (1.0 + bounds.magnitude())
    };
    for (index, value) in bounds.to_array().into_iter().enumerate() {
        let written = if index < 3 {
            value - margin
        } else {
            value + margin
        };
        let text = if exact {
            spell_exact(random, written)
        } else {
            spell_near(random, written)
        };
        line.push(&text);
    }
    let v = &line.values[start..];
    Bounds3::from_array([v[0], v[1], v[2], v[3], v[4], v[5]])
}

/// A primitive's P line: a scale and a move, tiny entries off the diagonal,
/// an inverse within 1e-8 of exact, and a box around it.
fn primitive(random: &mut Random, out: &mut String, material: usize) -> CsgNode {
    let shape = Shape::ALL[(random.next() % 4) as usize];
    let mut line = Line::new(&format!("P {} {material}", shape.name()));
    let scale: Vec<String> = (0..3)
        .map(|_| {
            let value = random.log_range(1e-6, 1e6);
            spell_near(random, value)
        })
        .collect();
    let offset: Vec<String> = (0..3).map(|_| awkward(random, 1e25, true, false)).collect();
    let tiny = |random: &mut Random| {
        let choice = random.next() % 4;
        match choice {
            0 => "0".to_string(),
            1 => "-0".to_string(),
            2 => {
                let subnormal = f64::from_bits(1 + random.next() % (1 << 52));
                spell_exact(random, subnormal)
            }
            _ => format!("-{}e-3{:02}", digits(random, 17), random.next() % 8),
        }
    };
    for row in 0..3 {
        for column in 0..3 {
            let text = if row == column {
                scale[row].clone()
            } else {
                tiny(random)
            };
            line.push(&text);
        }
        line.push(&offset[row]);
    }
    let forward = Affine3::from_row_major(line.values[..12].try_into().expect("12"));
    for row in 0..3 {
        let near = 1.0 + random.range(-1e-8, 1e-8);
        let inverse = near / parse(&scale[row]);
        for column in 0..3 {
            let text = if row == column {
                spell_near(random, inverse)
            } else {
                tiny(random)
            };
            line.push(&text);
        }
        let moved = -parse(&offset[row]) * inverse;
        let text = spell_near(random, moved);
        line.push(&text);
    }
    let backward = Affine3::from_row_major(line.values[12..24].try_into().expect("12"));
    let exact = random.next() % 4 == 0;
    let bounds = push_box(random, &mut line, &shape.bounds(&forward), exact);
    out.push_str(&line.text);
    out.push('\n');
    CsgNode::Leaf(Primitive {
        shape,
        material,
        world_from_object: forward,
        object_from_world: backward,
        bounds,
    })
}

fn object(random: &mut Random, out: &mut String, materials: usize) -> CsgNode {
    let pick = |random: &mut Random, out: &mut String| {
        let material = (random.next() % materials as u64) as usize;
        primitive(random, out, material)
    };
    let root = if random.next() % 2 == 0 {
        pick(random, out)
    } else {
        let left = pick(random, out);
        let right = pick(random, out);
        let (operator, symbol) = [
            (CsgOperator::Union, '+'),
            (CsgOperator::Intersection, '&'),
            (CsgOperator::Difference, '-'),
        ][(random.next() % 3) as usize];
        let mut line = Line::new(&symbol.to_string());
        let computed = operator.combine_bounds(&left.bounds(), &right.bounds());
        let exact = random.next() % 3 == 0;
        let bounds = push_box(random, &mut line, &computed, exact);
        out.push_str(&line.text);
        out.push('\n');
        CsgNode::Branch {
            operator,
            left: Box::new(left),
            right: Box::new(right),
            bounds,
        }
    };
    // The O line's box is the root's, spelled anew.
    let mut line = Line::new("O");
    push_box(random, &mut line, &root.bounds(), true);
    out.push_str(&line.text);
    out.push('\n');
    root
}

/// A seeded `.csd` and the scene std's parse of its numbers gives.
fn generated(random: &mut Random) -> (String, Scene) {
    let mut out = String::from("V portray-csd 1\n# awkward numbers\n");
    let camera = loop {
        let mut line = Line::new("C");
        for _ in 0..6 {
            let text = awkward(random, 1e30, true, false);
            line.push(&text);
        }
        let (position, target) = (line.vector(0), line.vector(3));
        if separated(position, target) {
            let focal_length = line.push(&awkward(random, 1e30, false, true));
            out.push_str(&line.text);
            out.push('\n');
            break Camera {
                position,
                target,
                focal_length,
                lens: None,
            };
        }
    };
    let color_line = |random: &mut Random, head: &str, intensity: bool| {
        let mut line = Line::new(head);
        if intensity {
            line.push(&awkward(random, 1e8, false, false));
        }
        for _ in 0..3 {
            line.push(&awkward(random, 1e30, false, false));
        }
        line
    };
    let ambient_line = color_line(random, "A", true);
    let ambient = Ambient {
        intensity: ambient_line.values[0],
        color: Color {
            red: ambient_line.values[1],
            green: ambient_line.values[2],
            blue: ambient_line.values[3],
        },
    };
    let background_line = color_line(random, "B", false);
    let background = Color {
        red: background_line.values[0],
        green: background_line.values[1],
        blue: background_line.values[2],
    };
    out.push_str(&format!(
        "{}\n{}\n",
        ambient_line.text, background_line.text
    ));

    let mut lights = Vec::new();
    for _ in 0..1 + random.next() % 3 {
        let fill = random.next() % 2 == 0;
        let mut line = color_line(random, &format!("L point {}", u8::from(fill)), true);
        for _ in 0..3 {
            line.push(&awkward(random, 1e30, true, false));
        }
        lights.push(Light {
            kind: LightKind::Point,
            fill,
            intensity: line.values[0],
            color: Color {
                red: line.values[1],
                green: line.values[2],
                blue: line.values[3],
            },
            position: line.vector(4),
        });
        out.push_str(&line.text);
        out.push('\n');
    }

    let mut materials = Vec::new();
    for _ in 0..1 + random.next() % 4 {
        let transparent = random.next() % 2 == 0;
        let pure = random.next() % 2 == 0;
        let kind = if transparent { "transparent" } else { "opaque" };
        let mut line = Line::new(&format!("M {kind}"));
        line.push(&awkward(random, 1e30, false, false));
        line.push(&awkward(random, 1e30, false, false));
        line.push(&awkward(random, 1e30, false, true));
        line.text.push_str(if pure { " 1" } else { " 0" });
        for _ in 0..3 {
            line.push(&awkward(random, 1e30, false, false));
        }
        let transparency = transparent.then(|| {
            let half_distance = line.push(&awkward(random, 1e300, false, true));
            let index = loop {
                let text = awkward(random, 1e30, false, true);
                if parse(&text) >= 1.0 {
                    break text;
                }
            };
            Transparency {
                half_distance,
                refractive_index: line.push(&index),
            }
        });
        let v = &line.values;
        materials.push(Material {
            specular: v[0],
            diffuse: v[1],
            roughness: v[2],
            pure,
            color: Color {
                red: v[3],
                green: v[4],
                blue: v[5],
            },
            transparency,
            glossy: false,
        });
        out.push_str(&line.text);
        out.push('\n');
    }

    let objects = (0..random.next() % 40)
        .map(|_| object(random, &mut out, materials.len()))
        .collect();
    let scene = Scene {
        camera,
        ambient,
        background,
        fog: None,
        lights,
        materials,
        objects,
        source: None,
        includes: Vec::new(),
    };
    (out, scene)
}

#[test]
fn the_reader_reads_numbers_as_str_parse_does() {
    let mut random = Random(0x0021_0004);
    for round in 0..300 {
        let (text, expected) = generated(&mut random);
        let scene = read_csd(&text, "awkward.csd", None)
            .unwrap_or_else(|error| panic!("round {round}: {error}\n{text}"));
        // Debug prints each double's shortest round trip and the sign of
        // zero: equal Debug text is equal bits.
        assert_eq!(
            format!("{scene:?}"),
            format!("{expected:?}"),
            "round {round}:\n{text}"
        );
    }
}
