"""The command-line reference, generated from the parsers the CLI itself builds
(``verification.cli.build_parser(command)``), so that it cannot drift from ``--help``."""

from __future__ import annotations

import argparse
import re

from beamcheck_docs.markdown import code, escape, fragment, table


def subcommand_parsers():
    """(name, parser) of every subcommand, with its options added."""
    from verification.cli import SUBCOMMANDS, build_parser

    for name in SUBCOMMANDS:
        parser = build_parser(name)
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        yield name, sub.choices[name]


def top_parser() -> argparse.ArgumentParser:
    from verification.cli import build_parser

    return build_parser()


def description(text: str) -> str:
    """A subcommand's description as Markdown: its paragraphs, and every indented block
    (the examples) as a console block."""
    out, block = [], []
    for line in (text or "").strip("\n").splitlines() + [""]:
        if line.startswith("    ") or (block and line.startswith("  ")):
            block.append(line[4:])
            continue
        if block:
            out.append("```console\n" + "\n".join(block).rstrip() + "\n```")
            block = []
        out.append(line)
    return re.sub(r"\n{3,}", "\n\n", "\n".join(out)).strip() + "\n"


def _value(action: argparse.Action) -> str:
    if action.nargs == 0:
        return ""
    if action.choices:
        return code("{" + ",".join(str(c) for c in action.choices) + "}")
    return code(action.metavar or action.dest.upper())


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, argparse.SUPPRESS) or action.required:
        return "required" if action.required else ""
    return code(action.default)


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help:
        return ""
    return escape(parser._get_formatter()._expand_help(action))


def options(parser: argparse.ArgumentParser) -> str:
    """The option tables of ``parser``, one per argument group, with the values,
    defaults and help texts argparse shows."""
    parts = []
    for group in parser._action_groups:
        actions = [
            a
            for a in group._group_actions
            if a.help is not argparse.SUPPRESS
            and not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))
        ]
        if not actions:
            continue
        rows = [
            (
                ", ".join(code(s) for s in a.option_strings) or code(a.dest),
                _value(a),
                _default(a),
                _help(parser, a),
            )
            for a in actions
        ]
        title = escape(group.title[0].upper() + group.title[1:])
        parts.append(
            f"**{title}**\n\n" + table(("option", "value", "default", "description"), rows)
        )
    return "\n".join(parts)


def usage(parser: argparse.ArgumentParser) -> str:
    return "```text\n" + parser.format_usage().strip() + "\n```\n"


def markdown() -> str:
    """The whole reference: the global options, then every subcommand."""
    top = top_parser()
    parts = ["## Global options\n", usage(top), options(top)]
    for name, parser in subcommand_parsers():
        parts += [
            f"## `beamcheck {name}`\n",
            description(parser.description),
            usage(parser),
            options(parser),
        ]
    return fragment(*parts)
