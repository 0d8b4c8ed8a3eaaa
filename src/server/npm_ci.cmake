# cmake -DNPM=npm -DDIR=viewer -DSTAMP=file -P npm_ci.cmake
# Installs the viewer's npm packages exactly as locked (npm ci) unless node_modules already holds
# that lockfile's install (npm writes node_modules/.package-lock.json); then touches STAMP.
set(lock ${DIR}/package-lock.json)
set(installed ${DIR}/node_modules/.package-lock.json)
if(NOT EXISTS ${installed} OR ${lock} IS_NEWER_THAN ${installed})
  message(STATUS "viewer: npm ci in ${DIR}")
  execute_process(COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
                  WORKING_DIRECTORY ${DIR} RESULT_VARIABLE result)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "viewer: 'npm ci' failed in ${DIR} (exit ${result}); the npm registry "
                        "must be reachable, or run scripts/install-deps.sh first")
  endif()
endif()
file(TOUCH ${STAMP})
