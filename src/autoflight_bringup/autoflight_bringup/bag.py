"""rosbag2-compatible bags (MCAP storage), ROS-free: writing, message definitions, metadata, info.

A bag is a directory holding one MCAP file ``<dirname>_0.mcap`` and a ``metadata.yaml``, laid
out as rosbag2 (Jazzy) writes them, so ``ros2 bag info/play``, ``rosbags`` and Foxglove read it:

* MCAP profile ``ros2``; no chunk compression (rosbag2's MCAP default); chunked and indexed.
* one schema per message type: name ``pkg/msg/Type``, encoding ``ros2msg``, data the full
  concatenated definition text exactly as rosbag2_storage_mcap builds it
  (:func:`message_definition`);
* one channel per topic: message encoding ``cdr``, metadata ``offered_qos_profiles`` (YAML, the
  version-9 string form) and ``topic_type_hash`` (``RIHS01_...``);
* messages: ``log_time`` = receive time, ``publish_time`` = the publisher's source timestamp;
* a ``rosbag2`` metadata record with ``serialized_metadata`` and a ``metadata.yaml`` in rosbag2's
  version-9 format (:func:`bag_metadata`), rewritten atomically on every
  :meth:`BagWriter.write_metadata` call and at :meth:`BagWriter.close`.

No rclpy import here; the recorder node (``recorder_node``) converts QoS profiles to
:class:`Qos` and hands raw CDR bytes to :class:`BagWriter`.
"""
import argparse
import datetime
import json
import os
import re
import sys
from dataclasses import dataclass

import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
STORAGE_ID = 'mcap'
SERIALIZATION_FORMAT = 'cdr'
SCHEMA_ENCODING = 'ros2msg'
PROFILE = 'ros2'
LIBRARY = 'autoflight recorder (mcap python)'
SEPARATOR = '=' * 80
METADATA_FILE = 'metadata.yaml'

#: rmw's RMW_DURATION_INFINITE (what publishers with default QoS offer), in ns
DURATION_INFINITE_NS = 9223372036854775807


class BagError(ValueError):
    """A bag that cannot be written or read as asked (bad directory, unknown type, ...)."""


# --------------------------------------------------------------------------------------------
# message definitions and type hashes (from the installed share/<pkg>/msg/ files)
# --------------------------------------------------------------------------------------------
_TYPE_RE = re.compile(r'^([a-zA-Z][a-zA-Z0-9_]*)/((?:msg|srv)/)?([a-zA-Z][a-zA-Z0-9_]*)$')
# the regex rosbag2_storage_mcap uses to find field types in a .msg text
_MSG_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = frozenset(('bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                         'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string'))


def split_type(type_name):
    """('pkg', 'msg', 'Type') of 'pkg/msg/Type' or 'pkg/Type'."""
    m = _TYPE_RE.match(type_name)
    if not m:
        raise BagError(f'message type name {type_name!r} is not of the form pkg/msg/Type')
    return m.group(1), (m.group(2) or 'msg/').rstrip('/'), m.group(3)


def normalize_type(type_name):
    """'pkg/msg/Type' for 'pkg/Type' or 'pkg/msg/Type'."""
    return '/'.join(split_type(type_name))


def _share_dirs(package):
    dirs = []
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(get_package_share_directory(package))
    except Exception:
        pass
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    for prefix in prefixes:
        d = os.path.join(prefix, 'share', package)
        if d not in dirs:
            dirs.append(d)
    return dirs


def interface_file(type_name, ext):
    """Path of share/<pkg>/<msg|srv>/<Type>.<ext> of an installed interface."""
    package, ns, name = split_type(type_name)
    for d in _share_dirs(package):
        path = os.path.join(d, ns, f'{name}.{ext}')
        if os.path.isfile(path):
            return path
    raise BagError(f'no {name}.{ext} of {package}/{ns} found (is the package installed?)')


def msg_dependencies(text, package):
    """Sorted complex field types ('pkg/Type') of a .msg text, as rosbag2 parses them."""
    deps = set()
    for m in _MSG_FIELD_TYPE_RE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if '/' in t else f'{package}/{t}')
    return sorted(deps)


def message_definition(type_name, _cache={}):
    """The ``ros2msg`` schema text rosbag2_storage_mcap stores for a type.

    The type's .msg text, then for each dependency (depth-first, each once, sorted per message)
    a newline, a line of 80 '=', ``MSG: pkg/Type`` and that type's .msg text.
    """
    type_name = normalize_type(type_name)
    if type_name in _cache:
        return _cache[type_name]
    seen = set()
    texts = {}

    def load(t):
        if t not in texts:
            with open(interface_file(t, 'msg'), encoding='utf-8') as f:
                texts[t] = f.read()
        return texts[t]

    def append(t, depth):
        if depth <= 0:
            raise BagError(f'message definition of {type_name} nests too deeply')
        text = load(t)
        out = [text]
        for dep in msg_dependencies(text, split_type(t)[0]):
            if dep not in seen:
                seen.add(dep)
                out.append(f'\n{SEPARATOR}\nMSG: {dep}\n')
                out.append(append(dep, depth - 1))
        return ''.join(out)

    result = append(type_name, 50)
    _cache[type_name] = result
    return result


def type_hash(type_name):
    """The ``RIHS01_...`` type description hash from the installed <Type>.json ('' if none)."""
    type_name = normalize_type(type_name)
    try:
        with open(interface_file(type_name, 'json'), encoding='utf-8') as f:
            doc = json.load(f)
    except (BagError, OSError, ValueError):
        return ''
    for h in doc.get('type_hashes', []):
        if h.get('type_name') == type_name:
            return h.get('hash_string', '')
    return ''


# --------------------------------------------------------------------------------------------
# QoS profiles in rosbag2's version-9 YAML form
# --------------------------------------------------------------------------------------------
@dataclass
class Qos:
    """A QoS profile as rosbag2 records it (policy names as rmw's *_to_str, durations in ns)."""
    history: str = 'keep_last'          # keep_last | keep_all | system_default | unknown
    depth: int = 10
    reliability: str = 'reliable'       # reliable | best_effort | system_default | unknown
    durability: str = 'volatile'        # volatile | transient_local | system_default | unknown
    deadline_ns: int = DURATION_INFINITE_NS
    lifespan_ns: int = DURATION_INFINITE_NS
    liveliness: str = 'automatic'       # automatic | manual_by_topic | system_default | unknown
    liveliness_lease_duration_ns: int = DURATION_INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def to_dict(self):
        def dur(ns):
            ns = int(ns)
            return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}
        return {
            'history': self.history,
            'depth': int(self.depth),
            'reliability': self.reliability,
            'durability': self.durability,
            'deadline': dur(self.deadline_ns),
            'lifespan': dur(self.lifespan_ns),
            'liveliness': self.liveliness,
            'liveliness_lease_duration': dur(self.liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': bool(self.avoid_ros_namespace_conventions),
        }


class _Dumper(yaml.SafeDumper):
    """Block-style YAML close to yaml-cpp's (indented sequences, '~' for null)."""

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


_Dumper.add_representer(type(None), lambda d, _: d.represent_scalar('tag:yaml.org,2002:null', '~'))


def dump_yaml(data):
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=1 << 16)


def qos_profiles_yaml(profiles):
    """The channel metadata string ``offered_qos_profiles`` (a YAML sequence, version 9)."""
    if not profiles:
        return ''
    return dump_yaml([p.to_dict() for p in profiles]).rstrip('\n')


# --------------------------------------------------------------------------------------------
# metadata.yaml
# --------------------------------------------------------------------------------------------
@dataclass
class TopicInfo:
    name: str
    type: str
    offered_qos_profiles: list
    type_description_hash: str
    channel_id: int = 0
    message_count: int = 0


def bag_metadata(topics, relative_file, start_ns, end_ns, message_count, custom_data=None,
                 ros_distro=ROS_DISTRO):
    """The ``rosbag2_bagfile_information`` dict (version 9), keys in rosbag2's order."""
    if message_count == 0:
        start_ns = end_ns = 0
    duration = max(0, int(end_ns) - int(start_ns))
    return {
        'version': METADATA_VERSION,
        'storage_identifier': STORAGE_ID,
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': int(start_ns)},
        'message_count': int(message_count),
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': t.name,
                'type': t.type,
                'serialization_format': SERIALIZATION_FORMAT,
                'offered_qos_profiles': [q.to_dict() for q in t.offered_qos_profiles],
                'type_description_hash': t.type_description_hash,
            }, 'message_count': int(t.message_count)} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [relative_file],
        'files': [{
            'path': relative_file,
            'starting_time': {'nanoseconds_since_epoch': int(start_ns)},
            'duration': {'nanoseconds': duration},
            'message_count': int(message_count),
        }],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ros_distro,
    }


def _write_atomic(path, text):
    tmp = f'{path}.tmp'
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------------
class BagWriter:
    """Writes one rosbag2 MCAP bag directory. Not thread-safe: call from one thread."""

    def __init__(self, out_dir, chunk_size=1 << 20, custom_data=None):
        out_dir = os.path.abspath(os.fspath(out_dir))
        if os.path.exists(out_dir) and (not os.path.isdir(out_dir) or os.listdir(out_dir)):
            raise BagError(f'output bag directory {out_dir} already exists and is not empty')
        os.makedirs(out_dir, exist_ok=True)
        self.out_dir = out_dir
        self.relative_file = f'{os.path.basename(out_dir)}_0.{STORAGE_ID}'
        self.path = os.path.join(out_dir, self.relative_file)
        self.custom_data = dict(custom_data or {})
        self._file = open(self.path, 'wb')
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.NONE)
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._schemas = {}        # type -> schema id
        self.topics = {}          # name -> TopicInfo
        self._counts = {}         # channel id -> count (hot path)
        self._seq = {}
        self.message_count = 0
        self.start_ns = None
        self.end_ns = None
        self.closed = False

    def add_topic(self, name, type_name, offered_qos_profiles=(), type_description_hash=None,
                  definition=None):
        """Register a topic (once); returns its channel id for :meth:`write`."""
        if name in self.topics:
            return self.topics[name].channel_id
        type_name = normalize_type(type_name)
        if type_name not in self._schemas:
            text = message_definition(type_name) if definition is None else definition
            self._schemas[type_name] = self._mcap.register_schema(
                name=type_name, encoding=SCHEMA_ENCODING, data=text.encode('utf-8'))
        if type_description_hash is None or type_description_hash in ('', 'INVALID'):
            type_description_hash = type_hash(type_name)
        profiles = list(offered_qos_profiles)
        cid = self._mcap.register_channel(
            topic=name, message_encoding=SERIALIZATION_FORMAT, schema_id=self._schemas[type_name],
            metadata={'offered_qos_profiles': qos_profiles_yaml(profiles),
                      'topic_type_hash': type_description_hash})
        self.topics[name] = TopicInfo(name, type_name, profiles, type_description_hash, cid)
        self._counts[cid] = 0
        self._seq[cid] = 0
        return cid

    def write(self, channel_id, log_time_ns, data, publish_time_ns=None):
        """Append one serialized (CDR) message."""
        seq = self._seq[channel_id] + 1
        self._seq[channel_id] = seq
        self._mcap.add_message(channel_id=channel_id, log_time=log_time_ns, data=data,
                               publish_time=log_time_ns if publish_time_ns is None
                               else publish_time_ns, sequence=seq)
        self._counts[channel_id] = seq
        self.message_count += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        if self.end_ns is None or log_time_ns > self.end_ns:
            self.end_ns = log_time_ns

    def counts(self):
        """{topic: messages written so far}."""
        return {t.name: self._counts[t.channel_id] for t in self.topics.values()}

    def metadata(self):
        topics = []
        for t in self.topics.values():
            t.message_count = self._counts[t.channel_id]
            topics.append(t)
        return bag_metadata(topics, self.relative_file, self.start_ns or 0, self.end_ns or 0,
                            self.message_count, self.custom_data)

    def write_metadata(self):
        """(Re)write metadata.yaml for what has been written so far (atomic replace)."""
        _write_atomic(os.path.join(self.out_dir, METADATA_FILE),
                      dump_yaml({'rosbag2_bagfile_information': self.metadata()}))

    def close(self):
        """Finish the MCAP file (summary, indexes) and write the final metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        info = self.metadata()
        try:
            self._mcap.add_metadata('rosbag2', {'serialized_metadata': dump_yaml(info)})
            self._mcap.finish()
        finally:
            self._file.close()
            self.write_metadata()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --------------------------------------------------------------------------------------------
# reading and info
# --------------------------------------------------------------------------------------------
def read_metadata(bag_dir):
    """The ``rosbag2_bagfile_information`` dict of a bag directory's metadata.yaml."""
    path = os.path.join(os.fspath(bag_dir), METADATA_FILE)
    try:
        with open(path, encoding='utf-8') as f:
            doc = yaml.safe_load(f)
    except FileNotFoundError:
        raise BagError(f'{bag_dir}: no {METADATA_FILE} (not a rosbag2 bag directory?)') from None
    if not isinstance(doc, dict) or 'rosbag2_bagfile_information' not in doc:
        raise BagError(f'{path}: not a rosbag2 metadata file')
    return doc['rosbag2_bagfile_information']


def mcap_files(bag_dir, info=None):
    bag_dir = os.fspath(bag_dir)
    if info is not None:
        return [os.path.join(bag_dir, p) for p in info.get('relative_file_paths', [])]
    return sorted(os.path.join(bag_dir, f) for f in os.listdir(bag_dir) if f.endswith('.mcap'))


def mcap_summary(path):
    """{'topics': {topic: (type, count)}, 'message_count', 'start_ns', 'end_ns'} of one MCAP."""
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    if summary is None or summary.statistics is None:
        raise BagError(f'{path}: the MCAP file has no summary (recording not closed cleanly?)')
    st = summary.statistics
    topics = {}
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        topics[ch.topic] = (schema.name if schema else '', st.channel_message_counts.get(cid, 0))
    return {'topics': topics, 'message_count': st.message_count,
            'start_ns': st.message_start_time, 'end_ns': st.message_end_time}


def verify(bag_dir, info=None):
    """Problems (list of str) between metadata.yaml and the MCAP summaries; [] if consistent."""
    info = read_metadata(bag_dir) if info is None else info
    problems = []
    meta_counts = {t['topic_metadata']['name']: int(t['message_count'])
                   for t in info.get('topics_with_message_count', [])}
    mcap_counts, total = {}, 0
    for path in mcap_files(bag_dir, info):
        try:
            s = mcap_summary(path)
        except (OSError, BagError, Exception) as e:
            problems.append(f'{os.path.basename(path)}: {e}')
            continue
        total += s['message_count']
        for topic, (_, n) in s['topics'].items():
            mcap_counts[topic] = mcap_counts.get(topic, 0) + n
    if problems:
        return problems
    if total != int(info.get('message_count', -1)):
        problems.append(f"message_count {info.get('message_count')} in {METADATA_FILE}, "
                        f'{total} in the MCAP summary')
    for topic in sorted(set(meta_counts) | set(mcap_counts)):
        a, b = meta_counts.get(topic), mcap_counts.get(topic)
        if a != b:
            problems.append(f'{topic}: {a} messages in {METADATA_FILE}, {b} in the MCAP summary')
    return problems


def _fmt_time(ns):
    dt = datetime.datetime.fromtimestamp(ns / 1e9)
    return (f"{dt.strftime('%b %e %Y %H:%M:%S')}.{ns % 1_000_000_000:09d} "
            f'({ns // 1_000_000_000}.{ns % 1_000_000_000:09d})')


def _fmt_size(n):
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return f'{n:.1f} {unit}' if unit != 'B' else f'{n} B'
        n /= 1024.0
    return f'{n:.1f} GiB'


def info_text(bag_dir, info=None):
    """A ``ros2 bag info``-style description of a bag."""
    info = read_metadata(bag_dir) if info is None else info
    files = info.get('relative_file_paths', [])
    size = sum(os.path.getsize(p) for p in mcap_files(bag_dir, info) if os.path.exists(p))
    start = int(info['starting_time']['nanoseconds_since_epoch'])
    dur = int(info['duration']['nanoseconds'])
    lab = 19
    lines = ['',
             f"{'Files:':<{lab}}{files[0] if files else ''}"]
    lines += [' ' * lab + f for f in files[1:]]
    lines += [f"{'Bag size:':<{lab}}{_fmt_size(size)}",
              f"{'Storage id:':<{lab}}{info.get('storage_identifier', '')}",
              f"{'ROS Distro:':<{lab}}{info.get('ros_distro', '')}",
              f"{'Duration:':<{lab}}{dur // 1_000_000_000}.{dur % 1_000_000_000:09d}s",
              f"{'Start:':<{lab}}{_fmt_time(start)}",
              f"{'End:':<{lab}}{_fmt_time(start + dur)}",
              f"{'Messages:':<{lab}}{info.get('message_count', 0)}"]
    topics = info.get('topics_with_message_count', [])
    if not topics:
        lines.append('Topic information: ')
    for i, t in enumerate(topics):
        md = t['topic_metadata']
        head = 'Topic information: ' if i == 0 else ' ' * lab
        lines.append(f"{head}Topic: {md['name']} | Type: {md['type']} | "
                     f"Count: {t['message_count']} | "
                     f"Serialization Format: {md.get('serialization_format', '')}")
    lines += [f"{'Service:':<{lab}}0", 'Service information: ']
    return '\n'.join(lines) + '\n'


def info_main(argv=None):
    """``autoflight info BAG``: print the bag's topics, types, counts and duration.

    Exit codes: 0 consistent bag, 1 metadata.yaml and the MCAP summary disagree,
    2 not a readable bag.
    """
    p = argparse.ArgumentParser(prog='autoflight info',
                                description='Describe a rosbag2 bag (like ros2 bag info).')
    p.add_argument('bag', help='bag directory (holding metadata.yaml)')
    try:
        args = p.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    try:
        if not os.path.isdir(args.bag):
            raise BagError(f'{args.bag}: no such bag directory')
        info = read_metadata(args.bag)
        text = info_text(args.bag, info)
        problems = verify(args.bag, info)
    except (BagError, OSError, KeyError, TypeError, ValueError) as e:
        print(f'autoflight info: error: {e}', file=sys.stderr)
        return 2
    sys.stdout.write(text)
    if problems:
        for pr in problems:
            print(f'autoflight info: inconsistent bag: {pr}', file=sys.stderr)
        return 1
    print('Verified:          message counts match the MCAP summary')
    return 0


if __name__ == '__main__':
    raise SystemExit(info_main())
