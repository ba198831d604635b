//! `sheetflow bench`: the benchmarks by name (fluid, dem, coupled, sheetflow, ranks; on several
//! MPI ranks also messages), one result line each.

use sheetflow::bench::ranks::RankBench;
use sheetflow::communicator::Communicator;

/// Run the benchmark `name` (all of them without one) on up to `largest` grains, on the ranks
/// of `world` where it runs on several.
pub fn bench(
    name: Option<&str>,
    largest: usize,
    ranks: &RankBench,
    world: &dyn Communicator,
) -> Result<(), String> {
    let print = |result: &sheetflow::bench::BenchResult| println!("{}", result.line());
    if world.size() > 1 {
        return match name {
            Some("dem") => {
                sheetflow::bench::ranks::dem(&mut { print }, world, largest);
                Ok(())
            }
            Some("ranks") => {
                sheetflow::bench::ranks::ranks(&mut { print }, world, ranks);
                Ok(())
            }
            Some("messages") => {
                sheetflow::bench::ranks::messages(world);
                Ok(())
            }
            Some("coupled") => {
                sheetflow::bench::coupled_on(&mut { print }, world);
                Ok(())
            }
            Some("fluid") => {
                let rank = world.rank();
                sheetflow::bench::fluid_on(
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
            sheetflow::bench::ranks::ranks(&mut { print }, world, ranks);
            Ok(())
        }
        None => {
            sheetflow::bench::fluid(&mut |result| println!("{}", result.line()));
            sheetflow::bench::dem(&mut |result| println!("{}", result.line()), largest);
            sheetflow::bench::coupled(&mut |result| println!("{}", result.line()));
            sheetflow::bench::sheetflow(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("sheetflow") => {
            sheetflow::bench::sheetflow(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("fluid") => {
            sheetflow::bench::fluid(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some("dem") => {
            sheetflow::bench::dem(&mut |result| println!("{}", result.line()), largest);
            Ok(())
        }
        Some("coupled") => {
            sheetflow::bench::coupled(&mut |result| println!("{}", result.line()));
            Ok(())
        }
        Some(other) => Err(format!(
            "unknown benchmark `{other}`: available: fluid, dem, coupled, sheetflow, ranks \
             (and, on several MPI ranks, messages)"
        )),
    }
}
