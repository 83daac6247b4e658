//! An N-link planar pendulum chain with joint springs and dampers, written with arrays and
//! loops: the derivation benchmark's stress case (the engine must not swell on chains), and
//! its 8-link instance. `pendulum_chain!(name, N)` stamps out a chain of N links (the
//! benchmarks use 2 to 32); the derivation benchmark reads the module inside the rule as text.

#![allow(dead_code)]

use biovib_macros::lagrangian;

/// A chain of `$links` links as module `$name` (with `lagrangian` in scope where it is used),
/// with the attribute's options after them if any (`pendulum_chain!(c, 16, linearize =
/// symbolic)`).
macro_rules! pendulum_chain {
    ($name:ident, $links:literal) => {
        pendulum_chain!($name, $links,);
    };
    ($name:ident, $links:literal, $($option:tt)*) => {
        #[lagrangian($($option)*)]
        pub mod $name {
            pub const LINKS: usize = $links;

            pub struct Params {
                /// Point mass at the end of each link, kg.
                pub m: [f64; LINKS],
                /// Link lengths, m.
                pub l: [f64; LINKS],
                /// Joint stiffness, N·m/rad.
                pub k: [f64; LINKS],
                /// Joint damping, N·m·s/rad.
                pub c: [f64; LINKS],
                pub g: f64,
            }

            pub struct Coords {
                /// Absolute link angles from the downward vertical, rad.
                pub theta: [f64; LINKS],
            }

            pub fn kinetic(p: &Params, q: &Coords, v: &Coords) -> f64 {
                let mut t = 0.0;
                let mut vx = 0.0;
                let mut vy = 0.0;
                for i in 0..LINKS {
                    vx += p.l[i] * q.theta[i].cos() * v.theta[i];
                    vy += p.l[i] * q.theta[i].sin() * v.theta[i];
                    t += 0.5 * p.m[i] * (vx * vx + vy * vy);
                }
                t
            }

            pub fn potential(p: &Params, q: &Coords) -> f64 {
                let mut e = 0.0;
                let mut height = 0.0;
                for i in 0..LINKS {
                    height -= p.l[i] * q.theta[i].cos();
                    e += p.m[i] * p.g * height;
                    let rel = if i == 0 {
                        q.theta[0]
                    } else {
                        q.theta[i] - q.theta[i - 1]
                    };
                    e += 0.5 * p.k[i] * rel * rel;
                }
                e
            }

            pub fn dissipation(p: &Params, v: &Coords) -> f64 {
                let mut d = 0.0;
                for i in 0..LINKS {
                    let rel = if i == 0 {
                        v.theta[0]
                    } else {
                        v.theta[i] - v.theta[i - 1]
                    };
                    d += 0.5 * p.c[i] * rel * rel;
                }
                d
            }
        }
        // end of the chain module
    };
}

pendulum_chain!(chain8, 8);
