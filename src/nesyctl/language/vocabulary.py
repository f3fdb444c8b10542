"""The words and phrases instructions are built from, each slot split into a shared part and a held-out part.

A ``Pool`` lists the alternatives for one slot. ``shared`` alternatives may appear in either split;
``held_out`` ones appear only in the ``eval`` split, so an evaluation on ``eval`` meets nouns, verbs,
relation phrases and carrier sentences that no prompt or example built from the ``bank`` split has seen.

Relation phrases describe where something is *relative to a reference*: ``{ref}`` is the reference's noun
phrase ("the blue cube", "red", "it") and ``{refs}`` its possessive ("the blue cube's", "red's", "its").
"Stative" phrases read well after "is" / "ends up" (used by every category, including inverted ones);
"destination" phrases only read well after a motion verb ("push it to the top of ...").
The Language-Table and CLEVR-Robot vocabularies (see FACTS.md) are the ``TEMPLATE_*`` pools.
Image coordinates: y grows downward, so ``above`` (smaller y) is "on top of", "higher than", "north of".
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Pool:
    """Alternatives for one slot: ``shared`` ones may appear in both splits, ``held_out`` only in ``eval``."""

    shared: tuple[str, ...]
    held_out: tuple[str, ...] = ()
    held_out_rate: float | None = None  # eval's chance of a held-out alternative; None: the sampler's default

    def __post_init__(self) -> None:
        if not self.shared:
            raise ValueError("a pool needs at least one shared alternative so the bank split can fill it")
        overlap = set(self.shared) & set(self.held_out)
        if overlap:
            raise ValueError(f"alternatives both shared and held out: {sorted(overlap)}")


def _pool(shared: str, held_out: str = "", held_out_rate: float | None = None) -> Pool:
    """Build a pool from '|'-separated alternatives (keeps the long lists below readable)."""
    return Pool(tuple(shared.split("|")), tuple(held_out.split("|")) if held_out else (), held_out_rate)


# --- markers -------------------------------------------------------------------------------------
# Plain "red" / "blue" dominate (repeated on purpose); the other shades are rare, as in real instructions.
RED_WORDS = _pool("red|" * 12 + "crimson|scarlet", "ruby|cherry-red|vermilion", held_out_rate=0.1)
BLUE_WORDS = _pool("blue|" * 12 + "navy|azure", "cobalt|sky-blue|royal blue", held_out_rate=0.1)
PLAIN_RED, PLAIN_BLUE = "red", "blue"  # bare marker names ("move red below blue") use the plain words
NOUNS = _pool(
    "object|object|block|cube|ball|sphere|disc|ring|star|marker|dot|chip|tile|bead|piece|item|token|square|"
    "circle|box|point|button|shape",
    "puck|pawn|pebble|coin|counter|knob|brick|cylinder|blob|checker",
)
OTHER_COLOURS = _pool("green|yellow|purple|orange|black", "white|pink|grey|brown|teal")

# --- verbs ---------------------------------------------------------------------------------------
TEMPLATE_VERBS = _pool("move|push|put|bring|slide|place|set|shift|nudge|drag|position",
                       "shove|scoot|roll|guide")
LEXICAL_VERBS = _pool("move|put|place|get|bring|carry|walk|steer|park|relocate|reposition",
                      "station|ferry|plant|lodge|drift")
UPWARD_VERBS = _pool("raise|lift|hoist", "elevate|perch")  # only with `above`
DOWNWARD_VERBS = _pool("lower|drop|tuck", "sink|slip")  # only with `below`

# present participle for "Would you mind moving ..."; every verb above that noisy forms may use
GERUNDS = {
    "move": "moving", "push": "pushing", "put": "putting", "bring": "bringing", "slide": "sliding",
    "place": "placing", "set": "setting", "shift": "shifting", "nudge": "nudging", "drag": "dragging",
    "position": "positioning", "shove": "shoving", "scoot": "scooting", "roll": "rolling", "guide": "guiding",
}

# --- relation phrases ----------------------------------------------------------------------------
TEMPLATE_STATIVE: dict[str, Pool] = {
    "right_of": _pool("to the right of {ref}|right of {ref}|just right of {ref}|to the right side of {ref}",
                      "on the right side of {ref}|directly to the right of {ref}"),
    "left_of": _pool("to the left of {ref}|left of {ref}|just left of {ref}|to the left side of {ref}",
                     "on the left side of {ref}|directly to the left of {ref}"),
    "above": _pool("above {ref}|just above {ref}|on the top side of {ref}", "directly above {ref}"),
    "below": _pool("below {ref}|just below {ref}|on the bottom side of {ref}", "directly below {ref}"),
}
TEMPLATE_DESTINATION: dict[str, Pool] = {
    "right_of": TEMPLATE_STATIVE["right_of"],
    "left_of": TEMPLATE_STATIVE["left_of"],
    "above": _pool("to the top of {ref}|to the top side of {ref}|above {ref}", "up to the top side of {ref}"),
    "below": _pool("to the bottom of {ref}|to the bottom side of {ref}|below {ref}",
                   "down to the bottom side of {ref}"),
}
LEXICAL_STATIVE: dict[str, Pool] = {
    "right_of": _pool(
        "east of {ref}|to {refs} right|on {refs} right|to {refs} right-hand side|"
        "on the right-hand side of {ref}|further right than {ref}|more to the right than {ref}",
        "to the east of {ref}|on {refs} right side|farther right than {ref}|to the right-hand side of {ref}"),
    "left_of": _pool(
        "west of {ref}|to {refs} left|on {refs} left|to {refs} left-hand side|on the left-hand side of {ref}|"
        "further left than {ref}|more to the left than {ref}",
        "to the west of {ref}|on {refs} left side|farther left than {ref}|to the left-hand side of {ref}"),
    "above": _pool(
        "on top of {ref}|over {ref}|higher than {ref}|north of {ref}|further up than {ref}|up above {ref}",
        "atop {ref}|higher up than {ref}|to the north of {ref}|higher on the screen than {ref}"),
    "below": _pool(
        "under {ref}|beneath {ref}|underneath {ref}|lower than {ref}|south of {ref}|further down than {ref}",
        "down below {ref}|lower down than {ref}|to the south of {ref}|lower on the screen than {ref}"),
}
LEXICAL_DESTINATION: dict[str, Pool] = {
    "right_of": _pool("to a spot right of {ref}|over to the right of {ref}", "to a place east of {ref}"),
    "left_of": _pool("to a spot left of {ref}|over to the left of {ref}", "to a place west of {ref}"),
    "above": _pool("to a place over {ref}|to a spot above {ref}", "up past {ref}"),
    "below": _pool("to a place beneath {ref}|to a spot under {ref}", "down past {ref}"),
}
# "Move the red dot upward until it is past the blue dot": a direction of motion plus the reference
DIRECTION_ADVERBS: dict[str, Pool] = {
    "right_of": _pool("rightward|to the right", "rightwards"),
    "left_of": _pool("leftward|to the left", "leftwards"),
    "above": _pool("upward|up", "upwards"),
    "below": _pool("downward|down", "downwards"),
}
# terse relation words for "red -> right of blue"
TERSE_RELATIONS: dict[str, Pool] = {
    "right_of": _pool("right of|to the right of", "east of"),
    "left_of": _pool("left of|to the left of", "west of"),
    "above": _pool("above|over", "on top of"),
    "below": _pool("below|under", "beneath"),
}

# --- phrases for the `none` label ----------------------------------------------------------------
# spatial goals that are none of the four relations (diagonal, proximity, containment, ...)
NON_CARDINAL_PHRASES = _pool(
    "next to {ref}|near {ref}|close to {ref}|onto {ref}|on {ref}|into {ref}|around {ref}|"
    "far away from {ref}|toward {ref}|on {refs} diagonal|diagonally from {ref}|up and to the left of {ref}|"
    "down and to the right of {ref}|northeast of {ref}|at the same height as {ref}|touching {ref}",
    "beside {ref}|inside {ref}|away from {ref}|southwest of {ref}|to the upper right of {ref}|"
    "to the lower left of {ref}|level with {ref}|in line with {ref}|exactly where {ref} is",
)
OTHER_ACTIONS = _pool(
    "Rotate {red}|Spin {blue} around|Pick up {red} and hold it|Shake {red}|Remove {blue} from the board|"
    "Make {red} bigger|Leave {red} where it is|Swap {red} and {blue}|Move {red} far away|"
    "Move {red} a little|Flip {red} over|Move {red} to the corner|Move {red} to the middle of the board|"
    "Delete {blue}",
    "Duplicate {blue}|Wiggle {red} back and forth|Turn {red} upside down|Shrink {blue}|"
    "Move {red} somewhere else|Put {red} in the centre of the workspace|Lift {red} off the table",
)
COLOUR_CHANGES = _pool("Paint {target} {colour}|Make {target} {colour}|Turn {target} {colour}",
                       "Colour {target} {colour}|Change the colour of {target} to {colour}")
STANDALONE_NONE = _pool(
    "Hello there|Hi!|Good morning|Thanks|How are you?|What can you do?|Tell me a joke|Stop|Do nothing|"
    "Reset the board|Undo the last move|Do not move anything|Where is the red object?|"
    "How far apart are the two markers?|Which marker is the red one?|...|?|ok|hmm|asdf|red|blue|red blue",
    "Good evening|Thank you so much|Who are you?|What time is it?|Wait|Never mind|Start over|"
    "Is the red object above the blue object?|Is red to the left of blue?|Can you see the blue marker?|"
    "-|???|lorem ipsum|qwerty|move|blue red",
)

# --- carrier sentences, one pool per category ------------------------------------------------------
# Fields: {red} / {blue} noun phrases ("the red cube"), {red_bare} ("red cube"), {verb}; {dest} / {stative}
# a relation phrase relative to {blue}; {dest_it} / {stative_it} relative to "it" (blue, already named);
# {other_blue} / {other_it} a phrase for a *different* relation (contrast clauses); {adverb} a direction of
# motion. Inverted carriers: {pos} places blue relative to red ("it" or red's noun phrase), {pos_red}
# relative to a fresh mention of red. The first character of each sentence is capitalised afterwards.
TEMPLATE_CARRIERS = _pool(
    "{verb} {red} {dest}|{verb} {red} {dest}.|Can you help me {verb} {red} {dest}",
    "Can you {verb} {red} {dest}?|Keep {red} {stative}|{verb} {red} until it is {stative}",
)
LEXICAL_CARRIERS = _pool(
    "{verb} {red} {dest}|{red_bare}: go {dest}|Have {red} end up {stative}|I want {red} {stative}|"
    "Make sure {red} ends up {stative}|{verb} {red} so that it is {stative}|"
    "{verb} {red} {adverb} until it is past {blue}",
    "{red} needs to be {stative}|{red} belongs {stative}|Let {red} rest {stative}|"
    "{verb} {red} until it lies {stative}|Go {adverb} with {red} until it passes {blue}",
)
INVERTED_CARRIERS = _pool(
    "Move {red} so that {blue} ends up {pos}|Reposition {red} such that {blue} is {pos}|"
    "{blue} should be {pos_red} once you move {red}|Place {red} so {blue} is {pos}|"
    "Shift {red} until {blue} sits {pos}|{blue} must end up {pos_red}; move only {red}",
    "Arrange {red} so that {blue} lies {pos}|Get {red} to a spot where {blue} is {pos}|"
    "After you move {red}, {blue} should be {pos}|I want {blue} to be {pos_red}, so move {red}|"
    "Move {red} so that it has {blue} {pos}",
)
MULTI_CLAUSE_CARRIERS = _pool(
    "Keep {blue} still and {verb} {red} {dest_it}|{blue} does not move. {red} goes {stative_it}.|"
    "Take a look at both markers, then {verb} {red} {dest}|{red} must finish {stative}, {blue} stays put|"
    "First find {blue}. Then {verb} {red} {dest_it}.|Leave {blue} where it is; {red} should go {dest_it}|"
    "Don't touch {blue}. {verb} {red} {dest_it}.|{red} is currently {other_blue}; {verb} it {dest} instead|"
    "Do not put {red} {other_blue}. Put it {dest}.",
    "Without moving {blue}, {verb} {red} {dest_it}|Pick up {red}, carry it over and set it down {stative}|"
    "Ignore everything else on the table and {verb} {red} {dest}|"
    "{blue} is the anchor here. {verb} {red} {dest_it} and stop once it is there|"
    "Look at where {blue} is, and then {verb} {red} {dest_it}|{verb} {red} {dest}, not {other_it}",
)
# noisy: politeness around a clean imperative, and terse forms ({r}, {b} short marker names, {rel} terse)
POLITE_PREFIXES = _pool("please |pls |could you |can you |kindly |plz ", "would you mind |hey, ")
POLITE_SUFFIXES = _pool(", thanks| please| pls|!!|, ok?", " thx| ty|, cheers")
TERSE_CARRIERS = _pool("{r} -> {rel} {b}|{r}: {rel} {b}|{r} {rel} {b}|{r} {rel} {b} pls|pls {r} {rel} {b}",
                       "{r} => {rel} {b}|{r} >> {rel} {b}|{r} {rel} {b} asap|now {r} {rel} {b}")
TERSE_MARKERS = _pool("red|red obj|red one|the red one", "red thing|r3d")
TERSE_REFERENCES = _pool("blue|blue obj|the blue one", "blue thing|bleu")
# unknown (label none)
NON_CARDINAL_CARRIERS = _pool("{verb} {red} {where}|Can you {verb} {red} {where}?", "I want {red} {where}")
OTHER_OBJECT_CARRIERS = _pool("{verb} the {colour} {noun} {dest}",
                              "Can you {verb} the {colour} {noun} {dest}?")


def _all_pools() -> list[Pool]:
    pools = []
    for value in globals().values():
        if isinstance(value, Pool):
            pools.append(value)
        elif isinstance(value, dict) and value and all(isinstance(v, Pool) for v in value.values()):
            pools.extend(value.values())
    return pools


# every word that occurs only in held-out alternatives: a typo that happens to produce one is eval-only too
_SHARED_WORDS = frozenset(word for pool in _all_pools() for text in pool.shared for word in text.split())
HELD_OUT_WORDS = frozenset(word for pool in _all_pools() for text in pool.held_out for word in text.split()
                           if "{" not in word) - _SHARED_WORDS
