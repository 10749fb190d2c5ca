"""Occasions: what people ask ("what should I wear to a garden party?") and why a
garment suits it.

Every event carries *tags* (``formal``, ``warm``, ``cold``, ``office``,
``party``, ``active``, ``casual``, ``beach``, ``evening``); a garment suits the
tags its measured traits earn (:func:`suited_tags`): a hood, a turtleneck, or
long sleeves on every side with no bottom or a long one earn ``cold``; short,
small or no sleeves with no bottom or a short one ``warm`` and ``beach`` (short
trousers ``warm``); a floor-length or maxi skirt ``formal`` and ``evening``, a
fitted dress to the knee or mid-calf ``formal``; lapels, a pencil skirt or
full-length trousers ``office`` (never a micro-mini or short shorts); a mini
skirt, a strapless top or a full skirt ``party``; trousers and loose tops
``active``; everything ``casual``. An occasion is drawn
from the events whose tags the garment has (the most specific tag first), put
in a user's question or a stylist's answer, with a reason that names only
traits the garment has. The checker (:mod:`aipparel.data.check`) re-reads both.
"""

from __future__ import annotations

import random
from collections.abc import Mapping

from aipparel.data.rules import with_article

__all__ = ["EVENTS", "event_for", "occasion", "suited_tags"]

#: (event, tags). Events people type, from everyday to rare.
EVENTS: tuple[tuple[str, frozenset[str]], ...] = tuple(
    (event, frozenset(tags.split()))
    for event, tags in (
        ("a garden party", "party casual warm"),
        ("a summer wedding", "formal warm"),
        ("an evening wedding reception", "formal evening"),
        ("a black-tie gala", "formal evening"),
        ("a charity ball", "formal evening"),
        ("a classical concert", "formal evening"),
        ("the opera", "formal evening"),
        ("a night at the theatre", "formal evening"),
        ("a prom", "formal evening party"),
        ("an awards dinner", "formal evening"),
        ("a cocktail party", "party evening"),
        ("a rooftop birthday party", "party evening"),
        ("a night out dancing", "party evening"),
        ("a first date", "party casual"),
        ("a hen party", "party"),
        ("a bachelorette weekend", "party warm"),
        ("new year's eve", "party evening"),
        ("a karaoke night", "party evening"),
        ("a beach walk", "beach warm"),
        ("a beach bonfire", "beach warm"),
        ("a seaside holiday", "beach warm"),
        ("a boat trip", "beach warm"),
        ("a pool party", "beach warm party"),
        ("a tropical resort dinner", "warm evening"),
        ("a music festival", "warm party active"),
        ("a summer picnic", "warm casual"),
        ("a barbecue with the neighbours", "warm casual"),
        ("a farmers' market on a hot morning", "warm casual"),
        ("a heatwave in the city", "warm casual"),
        ("a day at the zoo", "casual active"),
        ("a weekend city break", "casual active"),
        ("a road trip", "casual active"),
        ("a long-haul flight", "casual active"),
        ("a hike in the hills", "active"),
        ("a bike ride along the river", "active"),
        ("an afternoon of errands", "casual"),
        ("a coffee with friends", "casual"),
        ("a lazy sunday brunch", "casual"),
        ("a movie night", "casual evening"),
        ("a book club meeting", "casual"),
        ("a pottery class", "casual active"),
        ("a walk in the park", "casual"),
        ("a visit to the grandparents", "casual"),
        ("a job interview", "office"),
        ("a board meeting", "office"),
        ("a client pitch", "office"),
        ("a conference talk", "office"),
        ("the first day at a new job", "office"),
        ("a business lunch", "office"),
        ("a networking event", "office evening"),
        ("a day at the office", "office"),
        ("a parent-teacher meeting", "office casual"),
        ("a graduation ceremony", "formal"),
        ("a christening", "formal"),
        ("a funeral", "formal"),
        ("a museum opening", "formal evening"),
        ("a winter walk", "cold"),
        ("a snowy weekend in the mountains", "cold active"),
        ("a christmas market", "cold casual"),
        ("a bonfire night", "cold evening"),
        ("a football match in november", "cold casual"),
        ("a rainy autumn afternoon", "cold casual"),
        ("a windy day at the coast", "cold"),
        ("a ski lodge evening", "cold evening"),
        ("an early morning dog walk", "cold active"),
        ("a camping trip", "cold active"),
        ("a stargazing night", "cold evening"),
        ("a chilly spring morning", "cold casual"),
        ("a vineyard wedding", "formal warm"),
        ("a registry office wedding", "formal"),
        ("a wedding rehearsal dinner", "formal evening"),
        ("an engagement party", "party evening"),
        ("a baby shower", "casual party"),
        ("a gender reveal picnic", "casual warm"),
        ("a retirement party", "party"),
        ("a family reunion", "casual"),
        ("an anniversary dinner", "formal evening"),
        ("a jazz club night", "party evening"),
        ("a gallery private view", "formal evening"),
        ("a fashion week show", "formal party"),
        ("a charity fun run afterparty", "party active"),
        ("a salsa class", "party active"),
        ("a swing dance social", "party active"),
        ("a tea dance", "party formal"),
        ("a masquerade ball", "formal evening party"),
        ("a murder mystery dinner", "party evening"),
        ("a wine tasting", "casual evening"),
        ("a cheese and wine evening", "casual evening"),
        ("a supper club", "casual evening"),
        ("a street food market", "casual active"),
        ("a flea market crawl", "casual active"),
        ("a vintage fair", "casual"),
        ("a craft fair", "casual"),
        ("a library talk", "casual"),
        ("a poetry reading", "casual evening"),
        ("a lecture at the university", "office casual"),
        ("a thesis defence", "office formal"),
        ("an open day at a college", "office casual"),
        ("a court hearing", "office formal"),
        ("a bank appointment", "office"),
        ("a sales conference", "office"),
        ("a trade fair stand", "office active"),
        ("a team offsite", "office casual"),
        ("a press launch", "office evening"),
        ("a radio interview", "office"),
        ("a photoshoot", "party"),
        ("a music video shoot", "party"),
        ("a theme park trip", "casual active warm"),
        ("a canal boat holiday", "casual active"),
        ("a lakeside barbecue", "warm casual"),
        ("a sailing weekend", "beach warm active"),
        ("a surf lesson", "beach warm active"),
        ("a snorkelling trip", "beach warm"),
        ("a spa day", "casual"),
        ("a yoga retreat", "active casual"),
        ("a mountain cabin weekend", "cold casual"),
        ("a frosty hike", "cold active"),
        ("an ice skating date", "cold party"),
        ("a snowball fight", "cold active"),
        ("a winter solstice walk", "cold"),
        ("a december carol concert", "cold evening"),
        ("a foggy harbour walk", "cold"),
        ("a storm-watching trip", "cold"),
        ("a northern lights tour", "cold evening"),
        ("a rainy day in the city", "cold casual"),
        ("a midsummer festival", "warm party"),
        ("a carnival parade", "warm party"),
        ("a desert safari", "warm active"),
        ("a safari lodge dinner", "warm evening"),
        ("a garden tea party", "warm casual party"),
        ("a strawberry picking day", "warm casual"),
        ("a day at the races", "formal warm"),
        ("a regatta", "formal warm"),
        ("a polo match", "formal warm"),
        ("a croquet afternoon", "warm casual"),
        ("a cricket match", "warm casual"),
        ("a tennis tournament", "warm casual"),
        ("a sunset cruise", "warm evening"),
        ("a beach wedding", "beach warm formal"),
        ("a lantern festival", "evening casual"),
        ("a night market", "evening casual"),
        ("a drive-in movie", "evening casual"),
        ("a board game night", "casual evening"),
        ("a sleepover", "casual"),
        ("a school reunion", "party"),
        ("a housewarming", "casual party"),
        ("a dinner party at home", "casual evening"),
        ("a picnic concert", "warm casual"),
        ("a botanical garden visit", "casual"),
        ("an aquarium trip", "casual"),
        ("a castle tour", "casual active"),
        ("a walking tour of the old town", "casual active"),
        ("a cathedral service", "formal"),
        ("a temple visit", "formal casual"),
        ("an eid celebration", "formal party"),
        ("a diwali party", "formal party evening"),
        ("a lunar new year dinner", "formal evening"),
        ("a thanksgiving dinner", "casual evening"),
        ("a bar mitzvah", "formal party"),
        ("a quinceañera", "formal party evening"),
    )
)

_WHEN = (
    "",
    "",
    " this weekend",
    " next month",
    " on Saturday",
    " tomorrow",
    " next Friday",
    " next week",
    " tonight",
    " this Sunday",
)
_WHERE = (
    "",
    "",
    "",
    " in Porto",
    " in Seville",
    " in Naples",
    " in Copenhagen",
    " in Reykjavik",
    " in Dublin",
    " in Galway",
    " in Bath",
    " in York",
    " in Cardiff",
    " in Montreal",
    " in Chicago",
    " in Austin",
    " in Savannah",
    " in Melbourne",
    " in Auckland",
    " in Singapore",
    " in Seoul",
    " in Hanoi",
    " in Istanbul",
    " in Athens",
    " in Vienna",
    " in Prague",
    " in Kraków",
    " in Buenos Aires",
    " in Mexico City",
    " in Nairobi",
    " on the Amalfi coast",
    " in the Highlands",
    " in Cornwall",
    " in Provence",
    " in Tuscany",
    " at a country house",
    " at the town hall",
    " in a converted barn",
    " on a rooftop terrace",
    " at the marina",
    " in Lisbon",
    " in Barcelona",
    " in Kyoto",
    " in Edinburgh",
    " in Cape Town",
    " in Marrakesh",
    " in Vancouver",
    " in the countryside",
    " by the lake",
    " in a vineyard",
    " at my cousin's place",
    " downtown",
)
_WHO = (
    "my sister's",
    "my best friend's",
    "a colleague's",
    "my brother's",
    "our",
    "a friend's",
    "my cousin's",
    "my flatmate's",
    "my boss's",
    "my neighbour's",
    "an old schoolfriend's",
    "my aunt's",
    "my daughter's",
    "my son's",
)

_QUESTIONS = (
    "Got {event}{when} - ideas?",
    "What's a good outfit for {event}{where}?",
    "Can you suggest what to wear to {event}?",
    "I've been invited to {event}{where}. What would look right?",
    "Planning my outfit for {event}{when}.",
    "hi! what do people wear to {event}?",
    "Is there something I could sew for {event}{when}?",
    "Need inspiration for {event}{where}.",
    "Dress code question: {event}{when}.",
    "What to wear: {event}{where}?",
    "My plans: {event}{when}. Outfit?",
    "Recommend an outfit for {event}, please!",
    "Which garment would you make for {event}{where}?",
    "What should I wear to {event}{when}?",
    "what should i wear to {event}{where}",
    "What do I wear for {event}{when}?",
    "Any outfit ideas for {event}{where}?",
    "I'm going to {event}{when}. What should I sew?",
    "Help! I have {event}{where} and nothing to wear.",
    "Something to wear for {event}, please.",
    "What would suit {event}{where}?",
    "outfit for {event}{when}?",
    "Suggest something for {event}.",
    "I need an outfit for {event}{when}.",
    "Dressing for {event}{where} - what works?",
)
_ANSWERS = (
    "Going to {event}{where}? Try {a_name}; {reason}.",
    "{A_name} would be lovely for {event}{when}, as {reason}.",
    "My pick for {event}: {a_name}, because {reason}.",
    "You can't go wrong with {a_name} at {event}; {reason}.",
    "For {event}{when}, sew {a_name}: {reason}.",
    "{A_name} fits the bill for {event}{where} since {reason}.",
    "For {event}{where}, {a_name} works well: {reason}.",
    "{A_name} is a good choice for {event}; {reason}.",
    "Wear {a_name} to {event}{when}: {reason}.",
    "Heading to {event}? This {name} suits it, since {reason}.",
    "Ideal for {event}, because {reason}.",
    "Suited to {event}{where}, as {reason}.",
    "A fitting pick for {event}; {reason}.",
)

#: tags an event may carry only where the garment earns them
_CLIMATE = frozenset({"cold", "warm", "beach", "formal", "office"})
_TAG_ORDER = ("formal", "cold", "beach", "office", "warm", "party", "evening", "active", "casual")


def suited_tags(facts: Mapping, keywords: set[str]) -> dict[str, str]:
    """The occasion tags the garment earns, each with the reason (a clause that
    names only traits the garment has)."""
    sleeves = facts.get("sleeves")
    band = facts.get("bottom_band")
    upper, bottom = facts.get("upper"), facts.get("bottom")
    short_bottom = band in ("micro-mini", "mini", "short", "knee-length")
    long_bottom = band in ("maxi", "floor-length")
    full = bool(keywords & {"full flare", "very full flare", "flared", "A-line", "wide godets"})
    every = facts.get("all_sleeves") or {sleeves}
    bare = bool(upper) and (facts.get("strapless") or every <= {None, "cap", "short"})
    armless = bool(upper) and (facts.get("strapless") or every <= {None})
    out: dict[str, str] = {"casual": "it is simple and comfortable"}
    if "hood" in keywords:
        out["cold"] = "the hood keeps your head warm"
    elif "turtleneck" in keywords:
        out["cold"] = "the turtleneck covers the neck against the cold"
    elif every == {"long"} and (not bottom or band in ("full-length", "maxi", "floor-length")):
        out["cold"] = "the long sleeves and long length keep you warm"
    if bare and (not bottom or short_bottom) and "cold" not in out:
        out["warm"] = (
            "the short length and bare arms keep it cool"
            if armless
            else "the short length and short sleeves keep it cool"
            if "cap" not in every
            else "the short length and small sleeves keep it cool"
        )
        out["beach"] = "it is light and short"
    elif (
        bottom == "Pants" and band == "short" and sleeves in (None, "cap", "short", "elbow-length")
    ):
        out["warm"] = "short legs keep you cool"
    if long_bottom and bottom != "Pants":
        out["formal"] = "the long skirt looks elegant"
        out["evening"] = "a long skirt reads as evening wear"
    elif facts.get("fitted") and bottom and bottom != "Pants" and band in ("knee-length", "midi"):
        out["formal"] = f"the fitted bodice and {band} skirt look polished"
    if keywords & {"lapel collar", "standing lapel collar"}:
        out["office"] = "the lapels give it a tailored look"
    elif bottom == "PencilSkirt" and band != "micro-mini":
        out["office"] = "the slim pencil skirt looks professional"
    elif bottom == "Pants" and band == "full-length":
        out["office"] = "full-length trousers are smart and practical"
    if band in ("micro-mini", "mini") and bottom != "Pants":
        out["party"] = "the short hem is playful and easy to dance in"
    elif facts.get("strapless"):
        out["party"] = "the strapless top is dressy"
        out.setdefault("evening", "the strapless top is dressy")
    elif full and bottom != "Pants":
        out["party"] = "the full skirt swings with every step"
    if band == "micro-mini" or (bottom == "Pants" and band == "short"):
        out.pop("office", None)  # too short for an office, whatever the collar
    if bottom == "Pants" or facts.get("loose"):
        out["active"] = (
            "it leaves room to move" if facts.get("loose") else "the legs let you move freely"
        )
    return out


def _a(phrase: str) -> str:
    if phrase.endswith(("s", "trousers", "shorts")) and not phrase.endswith(("ss", "dress")):
        return phrase
    return with_article(phrase)


def event_for(facts: Mapping, keywords: set[str], rng: random.Random) -> str:
    """An event the garment suits, with a place at times ("a vineyard wedding in
    Tuscany"), for a description that says what the garment is for."""
    tags = suited_tags(facts, keywords)
    earned = set(tags)
    events = [e for e, et in EVENTS if et <= earned] or [
        e for e, et in EVENTS if (et & _CLIMATE) <= earned
    ]
    return rng.choice(events) + rng.choice(_WHERE)


def occasion(name: str, facts: Mapping, keywords: set[str], rng: random.Random) -> tuple[str, dict]:
    """An occasion text and what it was made from (event, tag, form)."""
    tags = suited_tags(facts, keywords)
    ranked = [t for t in _TAG_ORDER if t in tags]
    # the most specific tag most of the time, another one sometimes
    tag = ranked[0] if rng.random() < 0.6 else rng.choice(ranked)
    earned = set(tags)
    events = [e for e, et in EVENTS if tag in et and et <= earned] or [
        e for e, et in EVENTS if tag in et and (et & _CLIMATE) <= earned
    ]
    event = rng.choice(events)
    if event.startswith("a ") and "wedding" in event and rng.random() < 0.5:
        event = rng.choice(_WHO) + " " + event[2:]
    fields = {
        "event": event,
        "when": rng.choice(_WHEN),
        "where": rng.choice(_WHERE),
        "name": name,
        "a_name": _a(name),
        "A_name": _a(name)[:1].upper() + _a(name)[1:],
        "reason": tags[tag],
    }
    form = "question" if rng.random() < 0.5 else "answer"
    template = rng.choice(_QUESTIONS if form == "question" else _ANSWERS)
    text = template.format(**fields)
    if form == "question" and rng.random() < 0.3:
        wish = (
            ("light", "airy")
            if tag in ("warm", "beach")
            else ("warm", "cosy")
            if tag == "cold"
            else ()
        )
        text = text + " Something " + rng.choice((*wish, "simple", "easy to sew", "comfy")) + "."
    return text[:1].upper() + text[1:] if rng.random() < 0.8 else text, {
        "event": event,
        "tag": tag,
        "form": form,
        "reason": tags[tag] if form == "answer" else None,
    }
