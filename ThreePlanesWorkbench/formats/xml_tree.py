"""XML read safely into an element tree that knows every element's line and parent.

Parsed with the standard library's expat, which never fetches external
entities; a DOCTYPE or ENTITY declaration is refused outright (no entity
expansion at all). Element names are local (namespaces kept aside), so that a
reader's messages name ``Ancestor id=N/Element`` and a line. The QIF reader
(``formats.qif``) is its user, and its refusals say so.
"""

import xml.etree.ElementTree as ET
import xml.parsers.expat as expat

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.text import read_bytes


class XmlTree:
    """An element tree with the line of every element and every element's parent."""

    def __init__(self, root, namespace, lines, parents):
        self.root, self.namespace, self.lines, self.parents = root, namespace, lines, parents

    def where(self, element):
        """``(line, 'Ancestor id=N/Element')`` of an element, for messages."""
        path, node = [element.tag], element
        while node in self.parents and "id" not in node.attrib:
            node = self.parents[node]
            path.append(node.tag)
        if "id" in node.attrib:
            path[-1] = f"{node.tag} id={node.attrib['id']}"
        return self.lines.get(element), "/".join(reversed(path[-3:]))


def parse_xml(path):
    """Parse ``path`` with expat into an ElementTree of local names (see :class:`XmlTree`).

    Raises :class:`InputError` for unreadable or malformed XML and for any DOCTYPE
    or ENTITY declaration.
    """
    data = read_bytes(path)
    parser = expat.ParserCreate(namespace_separator=" ")
    parser.buffer_text = True
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack, lines, parents, texts, namespaces = [], {}, {}, {}, {}
    root = []

    def refuse(what):
        def handler(*_):
            raise InputError(f"{what}: refused (QIF needs none; entities could expand or "
                             "fetch data)", file=path, line=parser.CurrentLineNumber)
        return handler

    def start(name, attrs):
        namespace, _, local = name.rpartition(" ")
        element = ET.Element(local, attrs)
        lines[element] = parser.CurrentLineNumber
        namespaces[element] = namespace
        if stack:
            parents[element] = stack[-1]
            stack[-1].append(element)
        else:
            root.append(element)
        stack.append(element)

    def end(_):
        element = stack.pop()
        element.text = "".join(texts.pop(element, []))

    def data_handler(text):
        if stack:
            texts.setdefault(stack[-1], []).append(text)

    parser.StartDoctypeDeclHandler = refuse("a DOCTYPE declaration")
    parser.EntityDeclHandler = refuse("an ENTITY declaration")
    parser.ExternalEntityRefHandler = refuse("an external entity")
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = data_handler
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise InputError(f"not well-formed XML: {expat.ErrorString(exc.code)} (column "
                         f"{exc.offset + 1})", file=path, line=exc.lineno) from None
    except (LookupError, UnicodeError) as exc:  # an encoding Python does not know or cannot apply
        raise InputError(f"cannot decode the XML: {exc}", file=path,
                         line=parser.CurrentLineNumber) from None
    except RecursionError:
        raise InputError("XML nested too deeply", file=path) from None
    return XmlTree(root[0], namespaces[root[0]], lines, parents)
