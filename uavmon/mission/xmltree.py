"""A small XML tree with the line of every element, for reporting bad KML by line.

ElementTree keeps no line numbers; expat, which it is built on, knows them while parsing.
Namespaces are dropped from tag names (KML files mix kml:, gx: and none).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from xml.parsers import expat

from uavmon.errors import BadInput


@dataclass
class Node:
    tag: str
    line: int
    attrs: dict[str, str]
    children: list[Node] = field(default_factory=list)
    text: str = ""

    def find(self, tag: str) -> Node | None:
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[Node]:
        return [c for c in self.children if c.tag == tag]

    def iter(self, tag: str) -> list[Node]:
        """Every descendant (depth first, document order) with this tag."""
        found = []
        for child in self.children:
            if child.tag == tag:
                found.append(child)
            found.extend(child.iter(tag))
        return found


def _local(name: str) -> str:
    return name.rsplit(" ", 1)[-1].rsplit(":", 1)[-1]


def parse_xml(text: str, path: str | os.PathLike[str]) -> Node:
    """Parse XML text into Nodes; syntax errors are `BadInput` with `path:line:column`."""
    parser = expat.ParserCreate(namespace_separator=" ")
    root = Node("#document", 1, {})
    stack = [root]

    def start(name: str, attrs: dict[str, str]) -> None:
        node = Node(_local(name), parser.CurrentLineNumber, attrs)
        stack[-1].children.append(node)
        stack.append(node)

    def end(_name: str) -> None:
        stack.pop()

    def chars(data: str) -> None:
        stack[-1].text += data

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    try:
        parser.Parse(text.encode("utf-8"), True)
    except expat.ExpatError as exc:
        raise BadInput(f"{path}:{exc.lineno}:{exc.offset + 1}: XML syntax error: "
                       f"{expat.ErrorString(exc.code)}") from None
    if not root.children:
        raise BadInput(f"{path}:1: no XML element")
    return root.children[0]
