"""Checks real answers of camnavd against its OpenAPI document: the subset of JSON Schema the
document uses (type, nullable, required, properties, additionalProperties, items, enum,
minItems, maxItems, oneOf, $ref)."""
import json, re


class OpenApi:
    def __init__(self, document):
        self.doc = document
        self.seen = set()  # (path template, method, status) checked

    def _ref(self, ref):
        node = self.doc
        for part in ref.lstrip("#/").split("/"):
            node = node[part]
        return node

    def _resolve(self, node):
        while "$ref" in node:
            node = self._ref(node["$ref"])
        return node

    def errors(self, value, schema, where="$"):
        s = self._resolve(schema)
        if value is None:
            return [] if s.get("nullable") or not s else ["%s: null where not nullable" % where]
        if "oneOf" in s:
            ok = [alt for alt in s["oneOf"] if not self.errors(value, alt, where)]
            return [] if len(ok) == 1 else ["%s: matches %d of oneOf" % (where, len(ok))]
        out = []
        t = s.get("type")
        types = {"object": dict, "array": list, "string": str, "boolean": bool}
        if t in types and not isinstance(value, types[t]):
            return ["%s: %r is not %s" % (where, value, t)]
        if t == "integer" and (not isinstance(value, int) or isinstance(value, bool)):
            return ["%s: %r is not an integer" % (where, value)]
        if t == "number" and (not isinstance(value, (int, float)) or isinstance(value, bool)):
            return ["%s: %r is not a number" % (where, value)]
        if "enum" in s and value not in s["enum"]:
            out.append("%s: %r not in %s" % (where, value, s["enum"]))
        if t == "object":
            for key in s.get("required", []):
                if key not in value:
                    out.append("%s: missing %s" % (where, key))
            props = s.get("properties", {})
            for key, v in value.items():
                if key in props:
                    out += self.errors(v, props[key], where + "." + key)
                elif isinstance(s.get("additionalProperties"), dict):
                    out += self.errors(v, s["additionalProperties"], where + "." + key)
        if t == "array":
            if len(value) < s.get("minItems", 0) or len(value) > s.get("maxItems", 1 << 30):
                out.append("%s: %d items" % (where, len(value)))
            if "items" in s:
                for i, v in enumerate(value):
                    out += self.errors(v, s["items"], "%s[%d]" % (where, i))
        return out

    def template(self, path):
        """The document's path template that `path` (without query) matches."""
        for t in self.doc["paths"]:
            pattern = "^" + re.sub(r"\{[^}]+\}", "[^/]+", t) + "$"
            if re.match(pattern, path):
                return t
        return None

    def check(self, method, target, status, content_type, body):
        """Problems of one answer: the route, status and (for JSON) body must be documented."""
        path = target.split("?")[0]
        t = self.template(path)
        if t is None:
            return ["%s is not documented" % path]
        op = self.doc["paths"][t].get(method.lower())
        if op is None:
            return ["%s %s is not documented" % (method, t)]
        response = op["responses"].get(str(status))
        if response is None:
            return ["%s %s: status %d is not documented" % (method, t, status)]
        self.seen.add((t, method.lower(), str(status)))
        response = self._resolve(response)
        media = content_type.split(";")[0].strip()
        content = response.get("content", {})
        if content and media not in content:
            return ["%s %s %d: content type %s is not documented" % (method, t, status, media)]
        if media == "application/json":
            return ["%s %s %d: %s" % (method, t, status, e)
                    for e in self.errors(json.loads(body), content[media]["schema"])]
        return []
