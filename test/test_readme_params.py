# Copyright 2026 The hvtir_vibration authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The README's parameter tables say what the nodes declare: every name, (dyn), default and range."""
import math
import re
from pathlib import Path

import pytest

from hvtir_vibration.live.params import ParamSpec
from hvtir_vibration.live.specs.comparator_node import COMPARATOR_NODE
from hvtir_vibration.live.specs.imu_node import IMU_NODE, sensor_specs
from hvtir_vibration.live.specs.model_node import MODEL_NODE

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()
HEADER = "| parameter | type | default | range | meaning |"
#: The nodes whose section has a parameter table; a sensor's parameters are its rows {name}.<parameter>.
TABLES = {
    "model_node": list(MODEL_NODE),
    "imu_node": [*IMU_NODE, *sensor_specs("{name}")],
    "comparator_node": list(COMPARATOR_NODE),
}


def table_rows(node: str) -> dict[str, list[str]]:
    """Parameter -> its row's cells after the name, from the table under ``### <node>``; a (dyn) suffix kept."""
    section = README.split(f"\n### {node}\n", 1)[1].split("\n### ", 1)[0]
    lines = section.split(HEADER, 1)[1].strip().splitlines()[1:]  # past the |---| line
    rows = {}
    for line in lines:
        if not line.startswith("|"):
            break
        name, *cells = (cell.strip() for cell in line.strip().strip("|").split("|"))
        rows[name] = cells
    return rows


def as_number(text: str) -> float:
    return float(text.replace("−", "-").replace("2³¹-1", str(2 ** 31 - 1)))


def scalar_default(spec: ParamSpec) -> str | None:
    """The default as the table writes it, for a scalar whose default is one value (not a rule like 1 + i//2)."""
    default = spec.default
    if isinstance(default, bool):
        return str(default).lower()
    if isinstance(default, str):
        return f'"{default}"' if default == "" else default
    return None


@pytest.mark.parametrize("node", TABLES)
def test_each_declared_parameter_has_its_row_and_no_other(node):
    rows = {name.removesuffix(" (dyn)"): name.endswith(" (dyn)") for name in table_rows(node)}
    specs = {spec.name: spec for spec in TABLES[node]}
    assert set(rows) == set(specs)
    assert {name for name, dyn in rows.items() if dyn} == {name for name, spec in specs.items() if not spec.read_only}


@pytest.mark.parametrize("node", TABLES)
def test_the_defaults_and_ranges_are_the_declared_ones(node):
    rows = {name.removesuffix(" (dyn)"): cells for name, cells in table_rows(node).items()}
    for spec in TABLES[node]:
        _, default, bounds, _ = rows[spec.name]
        if isinstance(spec.default, (int, float)) and not isinstance(spec.default, bool) and "i" not in default:
            assert as_number(default) == pytest.approx(spec.default), spec.name
        elif scalar_default(spec) is not None and "{name}" not in default and " / " not in default:
            assert default == scalar_default(spec), spec.name
        if spec.bounds is not None:
            low, high = re.match(r"\[([^,\]]+), ([^\]]+)\]", bounds).groups()
            assert math.isclose(as_number(low), spec.bounds[0]) and math.isclose(as_number(high), spec.bounds[1]), \
                spec.name
