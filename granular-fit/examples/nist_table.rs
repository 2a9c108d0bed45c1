//! Print the NIST StRD certification table of the crate README:
//! `cargo run --release -p granular-fit --example nist_table`.
#![allow(missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let dir = common::nist_dir();
    println!(
        "| problem | start | params | std errors | RSS | evaluations | MINPACK port: params | its evaluations | Gauss-Newton: params | stop |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for problem in common::problems(&dir) {
        for which in 0..2 {
            let ours = problem.certify(which);
            let minpack = common::minpack(&problem, which);
            let gn = common::gauss_newton(&problem, which);
            match ours {
                Ok(c) => println!(
                    "| {} | {} | {:.1} | {:.1} | {:.1} | {} | {:.1} | {} | {:.1} | {:?} |",
                    problem.model.0,
                    which + 1,
                    c.parameter_digits,
                    c.error_digits,
                    c.rss_digits,
                    c.evaluations,
                    minpack.parameter_digits,
                    minpack.evaluations,
                    gn.parameter_digits,
                    c.stop
                ),
                Err(e) => println!(
                    "| {} | {} | error: {e} | | | | {:.1} | {:.1} | |",
                    problem.model.0,
                    which + 1,
                    minpack.parameter_digits,
                    gn.parameter_digits
                ),
            }
        }
    }
}
