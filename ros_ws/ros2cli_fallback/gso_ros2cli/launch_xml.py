"""The XML launch frontend (`*.launch.xml`) read into the entities the YAML reader makes,
so that one implementation resolves both (launch.py). XML carries text only, and
launch_xml reads it so (measured against the running launch 3.4.3: tests/data/launch):
a parameter's value is read as YAML (`value="100"` is an integer, `value="'100'"` a
string) or as its `type` says, `value-sep` splits it into a list; `scoped` and
`forwarding` are true or false. Child elements are an entity's lists: `<param>`,
`<remap>`, `<env>` of a node, `<choice>` of an arg, `<arg>` of an include, `<keep>` of a
group; anything else inside an entity is a child entity of a group / timer / launch."""
from __future__ import annotations

from xml.parsers import expat

from .errors import CliError

# element -> the attribute list its children of that tag go to
CHILD_LISTS = {
    "node": {"param": "param", "remap": "remap", "env": "env"},
    "executable": {"env": "env"},
    "arg": {"choice": "choice"},
    "include": {"arg": "arg"},
    "group": {"keep": "keep"},
    "reset": {"keep": "keep"},
    "param": {"param": "param"},
}
HOLDS_ENTITIES = {"launch", "group", "timer", "ros_timer"}
BOOLS = {"scoped", "forwarding", "emulate_tty"}
# attributes that are numbers (launch_xml converts their text; launch.py's YAML reader wants
# exactly that type, as launch_yaml)
NUMBERS = {"respawn_delay": float, "respawn_max_retries": int, "sigterm_timeout": float,
           "sigkill_timeout": float}
MAX_DEPTH = 100  # (read recursively: a deeper file is refused, not a RecursionError)


class _Element:
    __slots__ = ("tag", "attrs", "line", "children")

    def __init__(self, tag: str, attrs: dict, line: int):
        self.tag, self.attrs, self.line, self.children = tag, attrs, line, []


def parse(path: str, data: bytes) -> list:
    """The file's entities as the YAML reader has them ({kind: body} with '__line__')."""
    root = _tree(path, data)
    if root.tag != "launch":
        raise CliError(f"launch: {path}:{root.line}: the root element is <{root.tag}>, "
                       "not <launch>")
    return _entity_list(path, root)


def _tree(path: str, data: bytes) -> _Element:
    parser = expat.ParserCreate()
    stack: list[_Element] = []
    top: list[_Element] = []

    def start(tag, attrs):
        if len(stack) >= MAX_DEPTH:
            raise CliError(f"launch: {path}:{parser.CurrentLineNumber}: elements nested more "
                           f"than {MAX_DEPTH} deep")
        el = _Element(tag, attrs, parser.CurrentLineNumber)
        (stack[-1].children if stack else top).append(el)
        stack.append(el)

    def refuse_dtd(*_):  # (no entities, so no entity bombs)
        raise CliError(f"launch: {path}:{parser.CurrentLineNumber}: a DOCTYPE is not "
                       "allowed in a launch file")

    def text(chars):
        if chars.strip() and stack:
            raise CliError(f"launch: {path}:{parser.CurrentLineNumber}: text inside "
                           f"<{stack[-1].tag}> (launch files hold elements and attributes "
                           f"only): {chars.strip()[:40]!r}")
    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    parser.StartDoctypeDeclHandler = refuse_dtd
    parser.CharacterDataHandler = text
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise CliError(f"launch: {path} is not valid XML: {exc}") from None
    if not top:
        raise CliError(f"launch: {path} is not an XML launch file (no <launch>)")
    return top[0]


def _entity_list(path: str, el: _Element) -> list:
    return [{child.tag: _body(path, child), "__line__": child.line} for child in el.children]


def _body(path: str, el: _Element) -> dict:
    body: dict = {"__line__": el.line, "__xml__": True}
    for key, value in el.attrs.items():
        body[key] = _bool(path, el, key, value) if key in BOOLS else \
            _number(path, el, key, value) if key in NUMBERS else value
    lists = CHILD_LISTS.get(el.tag, {})
    entities = []
    for child in el.children:
        if child.tag in lists:
            body.setdefault(lists[child.tag], []).append(_body(path, child))
        elif el.tag in HOLDS_ENTITIES:
            entities.append({child.tag: _body(path, child), "__line__": child.line})
        else:
            raise CliError(f"launch: {path}:{child.line}: <{child.tag}> inside <{el.tag}> is "
                           "not supported by this launcher")
    if el.tag in HOLDS_ENTITIES:
        body["children"] = entities
    return body


def _bool(path: str, el: _Element, key: str, value: str) -> bool:
    if value.strip().lower() in ("true", "1"):
        return True
    if value.strip().lower() in ("false", "0"):
        return False
    raise CliError(f"launch: {path}:{el.line}: <{el.tag}> {key}={value!r} is not true or "
                   "false")


def _number(path: str, el: _Element, key: str, value: str):
    try:
        return NUMBERS[key](value)
    except ValueError:
        raise CliError(f"launch: {path}:{el.line}: <{el.tag}> {key}={value!r} is not "
                       f"{'an int' if NUMBERS[key] is int else 'a number'}") from None
