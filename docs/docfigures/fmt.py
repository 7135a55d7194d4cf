"""Number formatting shared by the renderers (one place, so the same figure reads the same
everywhere)."""


def f(x, nd=1):
    """Fixed point with nd decimals."""
    return f"{x:.{nd}f}"


def pct(x, nd=2):
    """A percentage already in percent units: 6.3857 -> '6.39 %'."""
    return f"{x:.{nd}f} %"


def signed_pct(ratio, nd=2):
    """A ratio as a signed percent deviation: 0.9974 -> '-0.26 %'."""
    return f"{100.0 * (ratio - 1.0):+.{nd}f} %"


def sci(x, nd=2):
    """Scientific notation as the bench scripts print it: 5.273e+07."""
    return f"{x:.{nd}e}"


def thousands(n):
    """An integer with thousands separators: 1001368 -> '1,001,368'."""
    return f"{int(n):,}"


def pm(mean, std, nd=2, unit=""):
    """'mean +- std' with a shared unit."""
    u = f" {unit}" if unit else ""
    return f"{mean:.{nd}f} +- {std:.{nd}f}{u}"


# a producer's command longer than this is named by its regenerate line in a block's caption, and
# written out once, in docs/producers.md
LONG_COMMAND = 200


def command_shown(e):
    """What a caption names for entry e: its command, or for a long one (a producer of many runs)
    the regenerate line that reruns it and a pointer to docs/producers.md, which lists the runs."""
    if len(e["command"]) > LONG_COMMAND and "name" in e:
        return f"`python docs/regenerate.py --only {e['name']}` (its runs: docs/producers.md)"
    return f"`{e['command']}`"


def provenance(*entries):
    """'`command`, date' for the entries a block shows (each command once; one date at the end
    when they were all run the same day)."""
    cmds, dates = [], []
    for e in entries:
        if command_shown(e) not in cmds:
            cmds.append(command_shown(e))
        if e["date"] not in dates:
            dates.append(e["date"])
    if len(dates) == 1:
        return "; ".join(cmds) + f", {dates[0]}"
    seen = []
    for e in entries:
        item = f"{command_shown(e)}, {e['date']}"
        if item not in seen:
            seen.append(item)
    return "; ".join(seen)


def compare(ours, theirs, below="below", above="above", same="equal to"):
    """The word that relates two figures, computed rather than typed."""
    if ours < theirs:
        return below
    if ours > theirs:
        return above
    return same


def table(header, rows):
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def span(values, nd=2):
    """'lo-hi' of a set of figures: [1.557, 1.554] -> '1.55-1.56'."""
    values = list(values)
    return f"{min(values):.{nd}f}-{max(values):.{nd}f}"
