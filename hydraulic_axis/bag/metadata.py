# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""rosbag2 ``metadata.yaml`` (version 9) for an MCAP bag: build, write, read."""

import os

import yaml

from hydraulic_axis import yamlutil
from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.qosyaml import dump_profiles, load_profiles

METADATA_FILE = 'metadata.yaml'
VERSION = 9


def build_metadata(files, topics, custom_data=None):
    """The ``rosbag2_bagfile_information`` mapping.

    Parameters
    ----------
    files : list of dict
        Per file: ``path`` (relative), ``start`` [ns], ``end`` [ns], ``count``.
    topics : list of dict
        Per topic: ``name``, ``type``, ``offered_qos_yaml``, ``type_hash``, ``count``.
    custom_data : dict, optional
        str -> str (rosbag2 reads it as a map of strings; None or empty: ``~``).
    """
    counted = [f for f in files if f['count']]
    start = min((f['start'] for f in counted), default=0)
    end = max((f['end'] for f in counted), default=0)
    return {'rosbag2_bagfile_information': {
        'version': VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f['count'] for f in files),
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': t['name'],
                'type': t['type'],
                'serialization_format': 'cdr',
                'offered_qos_profiles': load_profiles(t['offered_qos_yaml']),
                'type_description_hash': t['type_hash'],
            }, 'message_count': t['count']} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f['path'] for f in files],
        'files': [{
            'path': f['path'],
            'starting_time': {'nanoseconds_since_epoch': f['start'] if f['count'] else start},
            'duration': {'nanoseconds': f['end'] - f['start'] if f['count'] else 0},
            'message_count': f['count'],
        } for f in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': 'jazzy',
    }}


def dump_metadata(data):
    """YAML text of a metadata mapping (block style, rosbag2 key order)."""
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=False, width=1000)
    return text.replace('custom_data: null', 'custom_data: ~')


def write_metadata(directory, data):
    """Write ``metadata.yaml`` atomically (temporary file + rename)."""
    path = os.path.join(directory, METADATA_FILE)
    tmp = path + '.tmp'
    try:
        with open(tmp, 'w', encoding='utf-8') as f:
            f.write(dump_metadata(data))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise BagError(f'cannot write {path}: {exc.strerror or exc}') from None
    return path


def read_metadata(directory):
    """Parsed ``rosbag2_bagfile_information`` of ``directory/metadata.yaml`` (None if absent).

    ``offered_qos_profiles`` is returned as YAML text whether the file holds a list (version 9)
    or a string (older versions).
    """
    path = os.path.join(directory, METADATA_FILE)
    if not os.path.isfile(path):
        return None
    try:
        with open(path, encoding='utf-8') as f:
            data = yamlutil.safe_load(f)
        info = data['rosbag2_bagfile_information']
        for topic in info.get('topics_with_message_count') or []:
            meta = topic['topic_metadata']
            qos = meta.get('offered_qos_profiles', '')
            if isinstance(qos, list):
                meta['offered_qos_profiles'] = dump_profiles(qos)
            elif qos is None:
                meta['offered_qos_profiles'] = ''
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f'{path}: not a rosbag2 metadata file ({type(exc).__name__}: '
                       f'{str(exc).splitlines()[0] if str(exc) else ""})') from None
    if not isinstance(info, dict):
        raise BagError(f'{path}: not a rosbag2 metadata file')
    return info
