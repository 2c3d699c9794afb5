//! A plan cut into what a person tells apart: **legs**, the steps by which one robot goes,
//! picks the object up, carries it and puts it down (skills whose conditions have `effects`),
//! and **work**, every other step. A leg ends where its robot puts the object down, where another
//! robot's step or a work step comes, or before a second pick-up; so the paper's fetch
//! (`Navigate;Grasp;Navigate;Deposit`) and transfer (`Grasp;Navigate;Deposit`) are one leg each.

use skillchain_plan::{Conditions, Effect, Fact, Step};

/// One robot's moves between two pieces of work (see the module documentation).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct Leg {
    pub robot: String,
    /// It moves before it picks up (it goes to the object: a fetch, not a transfer).
    pub moves_to_pick: bool,
    pub picks_up: bool,
    /// It moves after the pick-up, or without one (carrying what it holds, or empty-handed).
    pub moves_on: bool,
    pub puts_down: bool,
}

/// A piece of a plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Piece {
    Leg(Leg),
    Work {
        /// The step in the catalog's spelling (as given when the catalog lacks it).
        step: Step,
        /// Its conditions require the object where the robot is or in its hands: the skill acts
        /// on the object ("cuts it"). Otherwise nothing says what it acts on ("flies").
        on_object: bool,
    },
}

/// `steps` (each in the catalog's spelling) as pieces, in plan order.
pub(crate) fn pieces(steps: &[Step], conditions: &Conditions) -> Vec<Piece> {
    let mut pieces = Vec::new();
    let mut leg: Option<Leg> = None;
    for step in steps {
        let declared = conditions.skills.get(&step.to_string());
        let effects = declared.map_or(&[][..], |d| &d.effects);
        if effects.is_empty() {
            pieces.extend(leg.take().map(Piece::Leg));
            let on_object = declared.is_some_and(|d| {
                d.requires
                    .iter()
                    .any(|f| matches!(f, Fact::ObjectHere | Fact::Holding))
            });
            pieces.push(Piece::Work {
                step: step.clone(),
                on_object,
            });
            continue;
        }
        if leg.as_ref().is_some_and(|l| l.robot != step.robot) {
            pieces.extend(leg.take().map(Piece::Leg));
        }
        for effect in effects {
            if *effect == Effect::PicksUp && leg.as_ref().is_some_and(|l| l.picks_up) {
                pieces.extend(leg.take().map(Piece::Leg));
            }
            let current = leg.get_or_insert_with(|| Leg {
                robot: step.robot.clone(),
                ..Leg::default()
            });
            match effect {
                Effect::Moves if current.picks_up => current.moves_on = true,
                Effect::Moves => current.moves_to_pick = true,
                Effect::PicksUp => current.picks_up = true,
                Effect::PutsDown => {
                    current.puts_down = true;
                    pieces.extend(leg.take().map(Piece::Leg));
                }
            }
        }
    }
    pieces.extend(leg.map(Piece::Leg));
    pieces
}

impl Leg {
    /// It moves at all.
    pub fn moves(&self) -> bool {
        self.moves_to_pick || self.moves_on
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_plan::{parse_plan, Catalog};

    fn pieces_of(text: &str) -> Vec<Piece> {
        let catalog = Catalog::skillchain_rtd();
        let plan = parse_plan(text, &catalog).unwrap();
        pieces(plan.steps(), &Conditions::skillchain_rtd())
    }

    fn leg(moves_to_pick: bool, picks_up: bool, moves_on: bool, puts_down: bool) -> Piece {
        Piece::Leg(Leg {
            robot: "Atlas".into(),
            moves_to_pick,
            picks_up,
            moves_on,
            puts_down,
        })
    }

    fn work(robot: &str, skill: &str) -> Piece {
        Piece::Work {
            step: Step::new(robot, skill),
            on_object: true,
        }
    }

    #[test]
    fn a_fetch_and_a_transfer_are_one_leg_each() {
        let fetch = leg(true, true, true, true);
        let transfer = leg(false, true, true, true);
        assert_eq!(
            pieces_of("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph"),
            [fetch.clone(), work("Vulcan", "Cut"), transfer, work("Iris", "Photograph")]
        );
        assert_eq!(
            pieces_of("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Join"),
            [fetch.clone(), fetch, work("Vulcan", "Join")]
        );
    }

    #[test]
    fn a_leg_ends_at_a_second_pick_up_and_at_the_plans_end() {
        assert_eq!(
            pieces_of("Atlas:Navigate;Atlas:Grasp;Atlas:Grasp;Atlas:Navigate"),
            [leg(true, true, false, false), leg(false, true, true, false)]
        );
        assert_eq!(
            pieces_of("Atlas:Navigate"),
            [leg(true, false, false, false)]
        );
    }

    #[test]
    fn without_conditions_every_step_is_work_on_nothing_known() {
        let plan = [Step::new("Atlas", "Grasp"), Step::new("Vulcan", "Cut")];
        assert_eq!(
            pieces(&plan, &Conditions::default()),
            plan.map(|step| Piece::Work {
                step,
                on_object: false
            })
        );
    }
}
