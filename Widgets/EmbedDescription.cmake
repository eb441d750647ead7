# SPDX-License-Identifier: BSD-3-Clause
# Turns a module description XML into a header holding it as a string constant.
file(READ ${IN} _xml)
file(WRITE ${OUT} "// Generated from ${IN}; do not edit.\n#pragma once\nstatic const char * const kModuleDescription = R\"obscuraxml(${_xml})obscuraxml\";\n")
