# cmake -DINPUT=FILE -DOUTPUT=FILE.cpp -DSYMBOL=NAME -P EmbedText.cmake: FILE's text as
# `extern const char semfield::NAME[]`, a raw string literal (the report inlines the bundled
# viewer script this way, and `semfield batch` writes its workflow's files from such copies,
# so the program carries them and needs no file beside it at run time).
file(READ "${INPUT}" text)
set(delimiter "semfield_js")
string(FIND "${text}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter ')${delimiter}\"'")
endif()
string(TOLOWER "${text}" lower)
string(FIND "${lower}" "</script" script_end)
if(NOT script_end EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains '</script', which would end the page's <script> early")
endif()
file(WRITE "${OUTPUT}.tmp"
     "// Generated from ${INPUT} by cmake/EmbedText.cmake.\n"
     "namespace semfield {\nextern const char ${SYMBOL}[];\n"
     "const char ${SYMBOL}[] = R\"${delimiter}(${text})${delimiter}\";\n}  // namespace semfield\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
