//! `sheetflow bench`: the benchmarks by name (fluid, dem, coupled, sheetflow, ranks; on several
//! MPI ranks also messages), one result line each.

use crate::bench::ranks::RankBench;
use sheetflow::communicator::Communicator;

/// Run the benchmark `name` (all of them without one) on up to `largest` grains, on the ranks
/// of `world` where it runs on several.
pub fn bench(
    name: Option<&str>,
    largest: usize,
    ranks: &RankBench,
    world: &dyn Communicator,
) -> Result<(), String> {
    let print = |result: &crate::bench::BenchResult| println!("{}", result.line());
    if world.size() > 1 {
        return match name {
            Some("dem") => {
                crate::bench::ranks::dem(&mut { print }, world, largest);
                Ok(())
            }
            Some("ranks") => {
                crate::bench::ranks::ranks(&mut { print }, world, ranks);
                Ok(())
            }
            Some("messages") => {
                crate::bench::ranks::messages(world);
                Ok(())
            }
            Some("coupled") => {
                crate::bench::coupled_on(&mut { print }, world);
                Ok(())
            }
            Some("fluid") => {
                let rank = world.rank();
                crate::bench::fluid_on(
                    &mut |result| {
                        if rank == 0 {
                            print(result);
                        }
                    },
                    world,
                );
                Ok(())
            }
            _ => Err(format!(
                "on {} ranks `bench` runs `fluid`, `dem`, `coupled`, `ranks` and `messages` only",
                world.size()
            )),
        };
    }
    match name {
        Some("ranks") => {
            crate::bench::ranks::ranks(&mut { print }, world, ranks);
            Ok(())
        }
        None => {
            crate::bench::fluid(&mut |result| println!("{}", result.line()));
            crate::bench::dem(&mut |result| println!("{}", result.line()), largest);
            crate::bench::coupled(&mut |result| println!("{}", result.line()));
            crate::bench::sheetflow(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("sheetflow") => {
            crate::bench::sheetflow(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("fluid") => {
            crate::bench::fluid(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("dem") => {
            crate::bench::dem(&mut |result| println!("{}", result.line()), largest);
            Ok(())
        }
        Some("coupled") => {
            crate::bench::coupled(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some(other) => Err(format!(
            "unknown benchmark `{other}`: available: fluid, dem, coupled, sheetflow, ranks \
             (and, on several MPI ranks, messages)"
        )),
    }
}
