"""Strict YAML for config dataclasses: errors that name the file and line, or
the field, the value and what is allowed.

    read_yaml_file(path)        -> data as pydrake.common.yaml.yaml_load_data
                                   gives it (tags as "_tag" keys); a file that
                                   is not UTF-8, a syntax error and a key given
                                   twice are errors naming the file and line
    parse_yaml_value(text, where)   one `--set` value
    load_typed(data, schema)    the dataclass object the data describes, in
                                   one walk that also rejects unknown keys, a
                                   mapping where a number belongs, a list of
                                   the wrong kind, an unknown tag: e.g.
                                   "controller.k: 200: allowed a list of numbers"
"""

import dataclasses
import numbers
import types
import typing

import yaml
from pydrake.common.yaml import yaml_load_data


class YamlInputError(ValueError):
    """Input that is not the YAML its schema allows; the message says where."""


def register_tagged(registry, tag, config_class, value, *, where, replace):
    """registry[config_class] = value, for a kind a scenario names by the YAML
    tag `!tag`: config_class must be a dataclass named `tag` (Drake's YAML
    reads a tag as the class name), and a tag already in `registry` is
    refused unless `replace` (which drops the old class). `where` opens
    each error message (e.g. "register_controller('X')")."""
    if not (isinstance(config_class, type)
            and dataclasses.is_dataclass(config_class)):
        raise ValueError(f"{where}: config_class = {config_class!r}; allowed: "
                         "a dataclass type")
    if config_class.__name__ != tag:
        raise ValueError(
            f"{where}: the config class is named {config_class.__name__!r}; "
            f"the YAML tag is the class's name, so use tag "
            f"{config_class.__name__!r} or rename the class")
    same_tag = [c for c in registry if c.__name__ == tag]
    if same_tag and not replace:
        raise ValueError(f"{where}: the tag is taken (by {same_tag[0].__module__}"
                         f".{tag}); pass replace=True to replace it")
    if not same_tag:
        registry[config_class] = value
        return
    # Replaced in place: the first class is still an untagged mapping's.
    items = [(config_class, value) if c is same_tag[0] else (c, v)
             for c, v in registry.items()]
    registry.clear()
    registry.update(items)


class _DuplicateKeyChecker(yaml.SafeLoader):
    """Composes the node tree (tags kept, nothing constructed) and rejects a
    mapping that repeats a key."""


def _check_duplicates(node, where):
    if isinstance(node, yaml.MappingNode):
        seen = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            if key is not None and key in seen:
                line = key_node.start_mark.line + 1
                raise YamlInputError(
                    f"{where}:{line}: key {key!r} is given twice (first on line "
                    f"{seen[key]}); allowed once")
            if key is not None:
                seen[key] = key_node.start_mark.line + 1
            _check_duplicates(value_node, where)
    elif isinstance(node, yaml.SequenceNode):
        for item in node.value:
            _check_duplicates(item, where)


def _syntax_error(error, where):
    mark = getattr(error, "problem_mark", None)
    problem = getattr(error, "problem", None) or str(error).splitlines()[0]
    if mark is not None:
        return YamlInputError(f"{where}:{mark.line + 1}:{mark.column + 1}: YAML "
                              f"syntax: {problem}")
    return YamlInputError(f"{where}: YAML syntax: {problem}")


def parse_yaml_text(text, where):
    """The data of YAML `text` as yaml_load_data reads it (tags as "_tag");
    YamlInputError naming `where` and the line for a syntax error or a
    duplicate key."""
    try:
        node = yaml.compose(text, Loader=_DuplicateKeyChecker)
    except yaml.YAMLError as e:
        raise _syntax_error(e, where) from None
    if node is not None:
        _check_duplicates(node, where)
    try:
        return yaml_load_data(text)
    except (RuntimeError, ValueError, yaml.YAMLError) as e:
        raise _syntax_error(e, where) from None


def read_yaml_file(path):
    """The data of the YAML file `path` (see parse_yaml_text)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except UnicodeDecodeError as e:
        raise YamlInputError(f"{path}: not UTF-8 text (byte {e.start}); allowed "
                             "a UTF-8 YAML file") from None
    except OSError as e:
        raise YamlInputError(f"{path}: {e.strerror}") from None
    data = parse_yaml_text(text, path)
    if data is None:
        raise YamlInputError(f"{path}: empty (no YAML document); allowed a "
                             "mapping of scenario fields, e.g. 'controller: "
                             "!ObserverController {...}'")
    if not isinstance(data, dict):
        raise YamlInputError(f"{path}: {_shown(data)}: allowed a mapping of "
                             "scenario fields")
    return data


def parse_yaml_value(text, where):
    """One YAML value (as given to `--set key=value`); errors name `where`."""
    try:
        return parse_yaml_text(f"value: {text}", "value")["value"]
    except YamlInputError as e:
        problem = str(e).split(": ", 1)[1]  # without the synthetic line:column
        raise YamlInputError(f"{where}: {text!r}: {problem}") from None


def _shown(value, limit=80):
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _type_name(annotation):
    origin = typing.get_origin(annotation)
    if dataclasses.is_dataclass(annotation):
        return f"a mapping of {annotation.__name__} fields"
    if origin in (list, tuple):
        (item,) = typing.get_args(annotation)[:1] or (typing.Any,)
        return f"a list of {_type_name(item).removeprefix('a ')}s"
    return {float: "a number", int: "an integer", bool: "true or false",
            str: "a string"}.get(annotation, str(annotation))


def _union_members(annotation):
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return typing.get_args(annotation)
    return None


def _is_float_text(text):
    """YAML 1.1 reads 1.0e6 (no exponent sign) as a string; pydrake's loader
    converts such text to a float, and so do we."""
    try:
        float(text)
    except ValueError:
        return False
    return text.strip().lower() not in ("nan", "inf", "-inf", "+inf",
                                        "infinity", "-infinity")


def load_typed(data, schema, path="", default=None):
    """The `schema` object that `data` (as from yaml_load_data) describes, in
    one walk that checks as it builds. It merges as pydrake's yaml_load_typed
    does: a mapping updates the fields of `default` (or of schema()), a list
    or a scalar replaces the value, a tag chooses a Union's member (none: the
    first). Raises YamlInputError at the first place where `data` does not
    fit: "path: value: allowed ...".

    Why not yaml_load_typed: it reads YAML text, so data already read (with
    `--set` values applied) would be dumped and parsed again; and its
    messages do not always say where ("'int' object is not iterable")."""
    where = path or "scenario"
    members = _union_members(schema)
    if members is not None:
        options = [m for m in members if m is not type(None)]
        if data is None and type(None) in members:
            return None
        classes = {m.__name__: m for m in options if dataclasses.is_dataclass(m)}
        if classes and isinstance(data, dict):
            tag = data.get("_tag", "").lstrip("!") or options[0].__name__
            if tag not in classes:
                raise YamlInputError(
                    f"{where}: !{tag}: allowed "
                    + ", ".join(f"!{name}" for name in classes))
            chosen = classes[tag]
            return load_typed(data, chosen, path,
                              default if isinstance(default, chosen) else None)
        return load_typed(data, options[0], path, default)
    if dataclasses.is_dataclass(schema):
        if not isinstance(data, dict):
            raise YamlInputError(f"{where}: {_shown(data)}: allowed "
                                 f"{_type_name(schema)}")
        result = default if default is not None else schema()
        fields = [f.name for f in dataclasses.fields(schema)]  # in order
        hints = typing.get_type_hints(schema)
        for key, value in data.items():
            if key == "_tag":
                continue
            if key not in fields:
                raise YamlInputError(
                    f"{path + '.' if path else ''}{key}: unknown field of "
                    f"{schema.__name__}; allowed " + ", ".join(fields))
            setattr(result, key, load_typed(
                value, hints[key], f"{path + '.' if path else ''}{key}",
                getattr(result, key)))
        return result
    origin = typing.get_origin(schema)
    if origin in (list, tuple):
        if not isinstance(data, list):
            raise YamlInputError(f"{where}: {_shown(data)}: allowed "
                                 f"{_type_name(schema)}")
        (item,) = typing.get_args(schema)[:1] or (typing.Any,)
        return [load_typed(value, item, f"{where}[{i}]")
                for i, value in enumerate(data)]
    if schema is float:
        ok = ((isinstance(data, numbers.Real) and not isinstance(data, bool))
              or (isinstance(data, str) and _is_float_text(data)))
    elif schema is int:
        ok = isinstance(data, numbers.Integral) and not isinstance(data, bool)
    elif schema is bool:
        ok = isinstance(data, bool)
    elif schema is str:
        ok = isinstance(data, str)
    else:
        raise YamlInputError(f"{where}: a field of type {schema} is not read "
                             "from YAML here; allowed: dataclasses, lists, "
                             "numbers, booleans, strings, Optional and Union")
    if not ok:
        raise YamlInputError(f"{where}: {_shown(data)}: allowed "
                             f"{_type_name(schema)}")
    return schema(data)
