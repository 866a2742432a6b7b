#!/usr/bin/env bash
# Can this machine run the controller node in real time? Reports the kernel's preemption model,
# the real-time rlimits, isolated CPUs, CPU frequency governor, SMT, RT throttling, whether
# SCHED_FIFO is permitted, and a short cyclictest (Debian's rt-tests) against the control period,
# then says plainly what is missing. Runs without root where it can and names what it could not
# check.
#
#   check-target.sh [--period-us N | --robot arrow|spider4] [--duration-s S] [--cpu N]
#                   [--priority P] [--budget-percent B] [--json]
#
# Exit status: 0 ready, 1 not ready, 2 bad usage.
set -uo pipefail

usage() {
  cat <<'EOF'
Usage: check-target.sh [options]

Checks whether this machine can run the HIL controller node in real time.

  --period-us N        control period in µs (default 200, ARROW at 5 kHz; SPIDER4 is 400)
  --robot R            arrow (200 µs) or spider4 (400 µs): sets --period-us
  --duration-s S       cyclictest duration in seconds, 1-3600 (default 5)
  --cpu N              run cyclictest pinned to CPU N (the CPU the controller will use)
  --priority P         SCHED_FIFO priority of cyclictest, 1-99 (default 80, as the unit)
  --budget-percent B   worst wake-up latency allowed, in % of the period (default 25: the
                       controller must still read, compute and write inside the period)
  --no-cyclictest      skip the latency measurement (then the target is never "ready")
  --json               print one JSON object instead of the report
  -h, --help           this text

Exit status: 0 ready, 1 not ready (the report says what is missing), 2 bad usage.
EOF
}

die_usage() {
  echo "check-target.sh: $*" >&2
  echo "check-target.sh: run with --help for the options" >&2
  exit 2
}

period_us=200 duration_s=5 cpu="" priority=80 budget_percent=25 json=0 run_cyclictest=1
period_given="" robot_given=""
whole() { [[ $value =~ ^[0-9]+$ ]] && [ "$((10#$value))" -ge "$1" ] && [ "$((10#$value))" -le "$2" ]; }
cpu_online() {  # a CPU that exists and is online (cpu0 often has no "online" file)
  local dir=/sys/devices/system/cpu/cpu$1
  [ -d "$dir" ] || return 1
  [ -r "$dir/online" ] || return 0
  [ "$(cat "$dir/online")" = 1 ]
}
while [ $# -gt 0 ]; do
  opt=$1
  case "$opt" in
    -h|--help) usage; exit 0 ;;
    --json) json=1; shift; continue ;;
    --no-cyclictest) run_cyclictest=0; shift; continue ;;
    --period-us|--robot|--duration-s|--cpu|--priority|--budget-percent)
      [ $# -ge 2 ] || die_usage "option $opt needs a value"
      value=$2
      shift 2 ;;
    *) die_usage "unknown option '$opt' (expected --period-us --robot --duration-s --cpu --priority --budget-percent --no-cyclictest --json --help)" ;;
  esac
  case "$opt" in
    --period-us) whole 20 1000000 || die_usage "--period-us '$value': expected a whole number of microseconds 20-1000000"
                 period_us=$((10#$value)); period_given=1 ;;
    --robot) case "$value" in
               arrow) period_us=200 ;;
               spider4) period_us=400 ;;
               *) die_usage "--robot '$value': expected arrow or spider4" ;;
             esac
             robot_given=1 ;;
    --duration-s) whole 1 3600 || die_usage "--duration-s '$value': expected a whole number of seconds 1-3600"
                  duration_s=$((10#$value)) ;;
    --cpu) [[ $value =~ ^[0-9]+$ ]] || die_usage "--cpu '$value': expected a CPU number (0-$(($(nproc --all) - 1)) here)"
           cpu_online "$((10#$value))" ||
             die_usage "--cpu '$value': no such online CPU (this machine has CPUs $(cat /sys/devices/system/cpu/online))"
           cpu=$((10#$value)) ;;
    --priority) whole 1 99 || die_usage "--priority '$value': expected a whole number 1-99"
                priority=$((10#$value)) ;;
    --budget-percent) whole 1 100 || die_usage "--budget-percent '$value': expected a whole number 1-100"
                      budget_percent=$((10#$value)) ;;
  esac
done
[ -z "$period_given" ] || [ -z "$robot_given" ] || die_usage "--period-us and --robot both set the period: give one"

missing=() advice=() not_checked=()

# --- kernel preemption model -------------------------------------------------------------------
kernel_release=$(uname -r)
kernel_version=$(uname -v)
case " $kernel_version " in
  *" PREEMPT_RT "*) uname_model=PREEMPT_RT ;;
  *" PREEMPT_DYNAMIC "*) uname_model=PREEMPT_DYNAMIC ;;
  *" PREEMPT "*) uname_model=PREEMPT ;;
  *" PREEMPT_LAZY "*) uname_model=PREEMPT_LAZY ;;
  *) uname_model=none ;;
esac
sys_realtime=""
if [ -r /sys/kernel/realtime ]; then sys_realtime=$(cat /sys/kernel/realtime); fi

config_source="" config=""
if [ -r /proc/config.gz ]; then
  config=$(zcat /proc/config.gz 2>/dev/null | grep -E '^(# )?CONFIG_(PREEMPT|HZ|NO_HZ|RCU_NOCB)' || true)
  config_source=/proc/config.gz
elif [ -r "/boot/config-$kernel_release" ]; then
  config=$(grep -E '^(# )?CONFIG_(PREEMPT|HZ|NO_HZ|RCU_NOCB)' "/boot/config-$kernel_release" || true)
  config_source=/boot/config-$kernel_release
else
  not_checked+=("kernel build configuration (no /proc/config.gz or /boot/config-$kernel_release)")
fi
cfg() { grep -q "^CONFIG_$1=y" <<<"$config"; }
config_rt="" config_dynamic="" config_default="" config_hz=""
if [ -n "$config_source" ]; then
  cfg PREEMPT_RT && config_rt=yes || config_rt=no
  cfg PREEMPT_DYNAMIC && config_dynamic=yes || config_dynamic=no
  for m in NONE VOLUNTARY PREEMPT LAZY RT; do
    if cfg "PREEMPT_$m"; then config_default=$(tr 'A-Z' 'a-z' <<<"$m"); [ "$m" = PREEMPT ] && config_default=full; fi
  done
  config_hz=$(sed -n 's/^CONFIG_HZ=\([0-9]*\)$/\1/p' <<<"$config")
fi

cmdline=$(cat /proc/cmdline 2>/dev/null || true)
cmdline_param() { tr ' ' '\n' <<<"$cmdline" | sed -n "s/^$1=//p" | tail -1; }
preempt_current="" preempt_current_source=""
if [ -r /sys/kernel/debug/sched/preempt ]; then
  preempt_current=$(sed -n 's/.*(\([a-z]*\)).*/\1/p' /sys/kernel/debug/sched/preempt)
  preempt_current_source=/sys/kernel/debug/sched/preempt
elif [ "$config_dynamic" = yes ]; then
  if [ -n "$(cmdline_param preempt)" ]; then
    preempt_current=$(cmdline_param preempt)
    preempt_current_source="kernel command line preempt="
  elif [ -n "$config_default" ]; then
    preempt_current=$config_default
    preempt_current_source="inferred: build default, no preempt= on the command line"
  fi
  not_checked+=("current PREEMPT_DYNAMIC mode from /sys/kernel/debug/sched/preempt (not readable: debugfs not mounted or not root)")
fi

is_rt=no
if [ "$sys_realtime" = 1 ] || [ "$uname_model" = PREEMPT_RT ] || [ "$config_rt" = yes ]; then is_rt=yes; fi
if [ $is_rt = no ]; then
  detail="kernel $kernel_release is $uname_model"
  [ -n "$preempt_current" ] && detail+=" (mode: $preempt_current, $preempt_current_source)"
  missing+=("a PREEMPT_RT kernel: $detail; install linux-image-rt-amd64 (Debian) and boot it")
fi

# --- virtualisation ----------------------------------------------------------------------------
# A virtual machine matters (the hypervisor preempts the whole guest); a container does not by
# itself, so the two are asked separately.
virt_vm="" virt_container=""
if command -v systemd-detect-virt >/dev/null 2>&1; then
  virt_vm=$(systemd-detect-virt --vm 2>/dev/null || true)
  virt_container=$(systemd-detect-virt --container 2>/dev/null || true)
fi
if { [ -z "$virt_vm" ] || [ "$virt_vm" = none ]; } && grep -q '^flags.* hypervisor' /proc/cpuinfo 2>/dev/null; then
  virt_vm="hypervisor (cpuinfo flag)"
fi
[ -n "$virt_vm" ] || virt_vm=none
[ -n "$virt_container" ] || virt_container=none
virt=$virt_vm
if [ "$virt" != none ]; then
  advice+=("running in a virtual machine ($virt): the hypervisor can preempt the whole machine; measure on the real target")
fi

# --- rlimits and privileges --------------------------------------------------------------------
euid=$(id -u)
rtprio_limit=$(ulimit -r)
memlock_limit=$(ulimit -l)
has_cap() {  # bit number in CapEff
  local eff
  eff=$(sed -n 's/^CapEff:[[:space:]]*//p' /proc/self/status)
  [ -n "$eff" ] && (( (16#$eff >> $1) & 1 ))
}
cap_sys_nice=no cap_ipc_lock=no
has_cap 23 && cap_sys_nice=yes
has_cap 14 && cap_ipc_lock=yes
if [ "$memlock_limit" != unlimited ] && [ $cap_ipc_lock = no ]; then
  missing+=("memory locking: ulimit -l is $memlock_limit KiB and no CAP_IPC_LOCK; set LimitMEMLOCK=infinity (the unit does) or memlock unlimited in /etc/security/limits.d")
fi
if [ "$rtprio_limit" != unlimited ] && [ "$rtprio_limit" -lt "$priority" ] && [ $cap_sys_nice = no ]; then
  missing+=("real-time priority: ulimit -r is $rtprio_limit (< $priority) and no CAP_SYS_NICE; set LimitRTPRIO=$priority (the unit does) or rtprio in /etc/security/limits.d")
fi

# --- SCHED_FIFO permitted? (asked of the kernel, not inferred) ---------------------------------
fifo_permitted=no fifo_detail=""
if ! command -v chrt >/dev/null 2>&1; then
  not_checked+=("SCHED_FIFO (chrt not found; package util-linux)")
  fifo_permitted=unknown
elif fifo_detail=$(chrt -f "$priority" true 2>&1); then
  fifo_permitted=yes
  fifo_detail="chrt -f $priority succeeded"
else
  missing+=("SCHED_FIFO at priority $priority is refused for $(id -un): $fifo_detail")
fi
rt_runtime_us=$(cat /proc/sys/kernel/sched_rt_runtime_us 2>/dev/null || echo "")
rt_period_us=$(cat /proc/sys/kernel/sched_rt_period_us 2>/dev/null || echo "")
if [ -n "$rt_runtime_us" ] && [ "$rt_runtime_us" != -1 ]; then
  advice+=("RT throttling is on (sched_rt_runtime_us $rt_runtime_us of $rt_period_us): a runaway FIFO thread is stopped for $(( (rt_period_us - rt_runtime_us) / 1000 )) ms per second; keep it as a safety net or set -1 on a dedicated target")
fi

# --- CPUs: isolation, SMT, frequency governor --------------------------------------------------
cpus_online=$(cat /sys/devices/system/cpu/online 2>/dev/null || echo "")
isolated=$(cat /sys/devices/system/cpu/isolated 2>/dev/null || echo "")
nohz_full=$(cat /sys/devices/system/cpu/nohz_full 2>/dev/null || echo "")
[ "$nohz_full" = "(null)" ] && nohz_full=""
isolcpus_cmd=$(cmdline_param isolcpus)
nohz_full_cmd=$(cmdline_param nohz_full)
rcu_nocbs_cmd=$(cmdline_param rcu_nocbs)
in_list() {  # CPU LIST(e.g. 1,3-5)
  local c=$1 part lo hi
  IFS=, read -r -a parts <<<"$2"
  for part in "${parts[@]}"; do
    [ -n "$part" ] || continue
    lo=${part%-*} hi=${part#*-}
    [ "$c" -ge "$lo" ] && [ "$c" -le "$hi" ] && return 0
  done
  return 1
}
if [ -z "$isolated" ]; then
  advice+=("no isolated CPU: boot with isolcpus=N nohz_full=N rcu_nocbs=N (N = the controller's CPU) and set CPUAffinity=N in the unit")
elif [ -n "$cpu" ] && ! in_list "$cpu" "$isolated"; then
  advice+=("CPU $cpu is not among the isolated CPUs ($isolated): pin the controller to one of those")
fi
if [ -n "$isolated" ] && [ -z "$rcu_nocbs_cmd" ]; then
  advice+=("isolated CPUs without rcu_nocbs= on the kernel command line: RCU callbacks still run there")
fi

smt_control=$(cat /sys/devices/system/cpu/smt/control 2>/dev/null || echo "")
smt_active=$(cat /sys/devices/system/cpu/smt/active 2>/dev/null || echo "")
if [ -z "$smt_control" ]; then
  not_checked+=("SMT (no /sys/devices/system/cpu/smt)")
elif [ "$smt_active" = 1 ]; then
  advice+=("SMT is active: the sibling hyper-thread shares the controller's core; disable it (nosmt) or keep the sibling idle")
fi

governors=""
for g in /sys/devices/system/cpu/cpu[0-9]*/cpufreq/scaling_governor; do
  [ -r "$g" ] || continue
  c=${g#/sys/devices/system/cpu/cpu}; c=${c%%/*}
  governors+="cpu$c:$(cat "$g") "
done
governors=${governors% }
if [ -z "$governors" ]; then
  not_checked+=("CPU frequency governor (no cpufreq in /sys: fixed frequency or set by the hypervisor)")
elif grep -qv ':performance$' <<<"$(tr ' ' '\n' <<<"$governors")"; then
  advice+=("CPU frequency governor is not 'performance' everywhere ($governors): frequency changes add latency")
fi

# --- cyclictest --------------------------------------------------------------------------------
budget_us=$((period_us * budget_percent / 100))
ct_ran=no ct_policy="" ct_min="" ct_avg="" ct_max="" ct_p99="" ct_p999="" ct_total="" ct_overflows="" ct_note=""
hist_range=$((period_us * 10 > 2000 ? period_us * 10 : 2000))
if [ $run_cyclictest = 0 ]; then
  not_checked+=("wake-up latency (--no-cyclictest)")
  missing+=("a latency measurement (run without --no-cyclictest)")
elif ! command -v cyclictest >/dev/null 2>&1; then
  not_checked+=("wake-up latency (cyclictest not found: apt-get install rt-tests)")
  missing+=("a latency measurement: install rt-tests (cyclictest)")
elif [ "$fifo_permitted" != yes ]; then
  # cyclictest 2.4 refuses to run at all without the right to change scheduling policy.
  not_checked+=("wake-up latency: cyclictest needs SCHED_FIFO rights (run as root, or with rtprio >= $priority)")
  missing+=("a latency measurement at SCHED_FIFO (not possible for $(id -un) here)")
else
  loops=$((duration_s * 1000000 / period_us))
  args=(-i "$period_us" -l "$loops" -t 1 -q -h "$hist_range" -p "$priority")
  ct_policy="SCHED_FIFO $priority"
  if [ "$memlock_limit" = unlimited ] || [ $cap_ipc_lock = yes ]; then
    args=(-m "${args[@]}")
  else
    ct_policy+=", memory NOT locked (no memlock rights)"
  fi
  [ -n "$cpu" ] && args+=(-a "$cpu")
  ct_out=$(cyclictest "${args[@]}" 2>&1)
  ct_rc=$?
  ct_cmd="cyclictest ${args[*]}"
  if [ $ct_rc -ne 0 ] || ! grep -q '^# Max Latencies' <<<"$ct_out"; then
    ct_note="cyclictest failed (exit $ct_rc): $(tail -3 <<<"$ct_out" | tr '\n' ' ')"
    missing+=("a latency measurement: $ct_note")
  else
    ct_ran=yes
    num() { sed -n "s/^# $1: *0*\([0-9][0-9]*\|0\)$/\1/p" <<<"$ct_out" | head -1; }
    ct_total=$(num Total); ct_min=$(num "Min Latencies"); ct_avg=$(num "Avg Latencies"); ct_max=$(num "Max Latencies")
    ct_overflows=$(num "Histogram Overflows")
    # cyclictest's Total counts only the samples inside the histogram; the overflows are the rest.
    ct_total=$((ct_total + ct_overflows))
    # Percentiles from the 1-µs histogram; a percentile in the overflow is reported as ">range".
    read -r ct_p99 ct_p999 < <(awk -v total="$ct_total" -v range="$hist_range" '
      /^[0-9]+ +[0-9]+$/ { n = $2 + 0; b = $1 + 0; cum += n;
        if (!p99 && cum >= 0.99 * total) p99 = b; if (!p999 && cum >= 0.999 * total) p999 = b }
      END { printf "%s %s\n", (p99 == "" ? ">" range : p99), (p999 == "" ? ">" range : p999) }' <<<"$ct_out")
    if [ "$ct_max" -gt "$budget_us" ]; then
      missing+=("wake-up latency within $budget_us µs ($budget_percent% of the $period_us µs period): cyclictest measured max $ct_max µs (avg $ct_avg, p99 $ct_p99, p99.9 $ct_p999) over ${duration_s} s")
    fi
    if [ -z "$cpu" ]; then advice+=("cyclictest ran unpinned: give --cpu N for the controller's CPU"); fi
  fi
fi

ready=no
[ ${#missing[@]} -eq 0 ] && ready=yes

# --- report ------------------------------------------------------------------------------------
json_str() {
  local s=$1
  s=${s//\\/\\\\}; s=${s//\"/\\\"}; s=${s//$'\n'/\\n}; s=${s//$'\t'/\\t}; s=${s//$'\r'/}
  printf '"%s"' "$s"
}
json_num_or_null() { if [[ $1 =~ ^[0-9]+$ ]]; then printf '%s' "$1"; elif [ -z "$1" ]; then printf null; else json_str "$1"; fi; }
json_bool() { case "$1" in yes) printf true ;; no) printf false ;; *) printf null ;; esac; }
json_list() {
  local first=1 x
  printf '['
  for x in "$@"; do
    [ $first = 1 ] || printf ', '
    first=0
    json_str "$x"
  done
  printf ']'
}

if [ $json = 1 ]; then
  {
    printf '{\n'
    printf '  "ready": %s,\n' "$(json_bool $ready)"
    printf '  "period_us": %s, "budget_us": %s,\n' "$period_us" "$budget_us"
    printf '  "kernel": {"release": %s, "version": %s, "preempt_model": %s, "preempt_rt": %s, ' \
      "$(json_str "$kernel_release")" "$(json_str "$kernel_version")" "$(json_str "$uname_model")" "$(json_bool $is_rt)"
    printf '"sys_kernel_realtime": %s, "config_source": %s, "config_preempt_rt": %s, "config_preempt_dynamic": %s, ' \
      "$(json_num_or_null "$sys_realtime")" "$(json_str "$config_source")" "$(json_bool "$config_rt")" "$(json_bool "$config_dynamic")"
    printf '"config_preempt_default": %s, "config_hz": %s, "preempt_mode": %s, "preempt_mode_source": %s},\n' \
      "$(json_str "$config_default")" "$(json_num_or_null "$config_hz")" "$(json_str "$preempt_current")" "$(json_str "$preempt_current_source")"
    printf '  "virtualization": {"vm": %s, "container": %s},\n' "$(json_str "$virt_vm")" "$(json_str "$virt_container")"
    printf '  "limits": {"euid": %s, "rtprio": %s, "memlock_kib": %s, "cap_sys_nice": %s, "cap_ipc_lock": %s},\n' \
      "$euid" "$(json_num_or_null "$rtprio_limit")" "$(json_num_or_null "$memlock_limit")" "$(json_bool $cap_sys_nice)" "$(json_bool $cap_ipc_lock)"
    printf '  "sched_fifo": {"permitted": %s, "priority": %s, "detail": %s, "rt_runtime_us": %s, "rt_period_us": %s},\n' \
      "$(json_bool $fifo_permitted)" "$priority" "$(json_str "$fifo_detail")" "$(json_num_or_null "${rt_runtime_us#-}")" "$(json_num_or_null "$rt_period_us")"
    printf '  "cpus": {"online": %s, "isolated": %s, "nohz_full": %s, "cmdline_isolcpus": %s, "cmdline_nohz_full": %s, "cmdline_rcu_nocbs": %s, "smt_control": %s, "smt_active": %s, "governors": %s},\n' \
      "$(json_str "$cpus_online")" "$(json_str "$isolated")" "$(json_str "$nohz_full")" "$(json_str "$isolcpus_cmd")" \
      "$(json_str "$nohz_full_cmd")" "$(json_str "$rcu_nocbs_cmd")" "$(json_str "$smt_control")" "$(json_bool "$( [ "$smt_active" = 1 ] && echo yes || { [ "$smt_active" = 0 ] && echo no; } )")" "$(json_str "$governors")"
    printf '  "cyclictest": {"ran": %s, "command": %s, "policy": %s, "cpu": %s, "interval_us": %s, "duration_s": %s, "samples": %s, ' \
      "$(json_bool $ct_ran)" "$(json_str "${ct_cmd:-}")" "$(json_str "$ct_policy")" "$(json_num_or_null "$cpu")" "$period_us" "$duration_s" "$(json_num_or_null "$ct_total")"
    printf '"min_us": %s, "avg_us": %s, "max_us": %s, "p99_us": %s, "p999_us": %s, "histogram_overflows": %s, "note": %s},\n' \
      "$(json_num_or_null "$ct_min")" "$(json_num_or_null "$ct_avg")" "$(json_num_or_null "$ct_max")" "$(json_num_or_null "$ct_p99")" \
      "$(json_num_or_null "$ct_p999")" "$(json_num_or_null "$ct_overflows")" "$(json_str "$ct_note")"
    printf '  "missing": %s,\n' "$(json_list "${missing[@]+"${missing[@]}"}")"
    printf '  "advice": %s,\n' "$(json_list "${advice[@]+"${advice[@]}"}")"
    printf '  "not_checked": %s\n' "$(json_list "${not_checked[@]+"${not_checked[@]}"}")"
    printf '}\n'
  }
else
  echo "Real-time target check for the HIL controller node (period $period_us µs, latency budget $budget_us µs)"
  echo
  echo "kernel        $kernel_release, $kernel_version"
  echo "preemption    $uname_model$( [ $is_rt = yes ] && echo " (real-time)" || echo " (not real-time)" )"
  [ -n "$config_source" ] && echo "              config ($config_source): PREEMPT_RT=$config_rt PREEMPT_DYNAMIC=$config_dynamic default=$config_default HZ=$config_hz"
  [ -n "$preempt_current" ] && echo "              current mode: $preempt_current ($preempt_current_source)"
  echo "              /sys/kernel/realtime: ${sys_realtime:-absent}"
  echo "machine       virtual machine: $virt_vm; container: $virt_container; CPUs online $cpus_online"
  echo "limits        user $(id -un) (uid $euid): ulimit -r $rtprio_limit, ulimit -l $memlock_limit; CAP_SYS_NICE $cap_sys_nice, CAP_IPC_LOCK $cap_ipc_lock"
  echo "SCHED_FIFO    $fifo_permitted${fifo_detail:+ ($fifo_detail)}; RT throttling ${rt_runtime_us:-?}/${rt_period_us:-?} µs"
  echo "isolation     isolated: ${isolated:-none}; nohz_full: ${nohz_full:-none}; cmdline isolcpus=${isolcpus_cmd:-} nohz_full=${nohz_full_cmd:-} rcu_nocbs=${rcu_nocbs_cmd:-}"
  echo "SMT           control ${smt_control:-?}, active ${smt_active:-?}"
  echo "governor      ${governors:-not available}"
  if [ $ct_ran = yes ]; then
    echo "cyclictest    $ct_cmd"
    echo "              $ct_policy$( [ -n "$cpu" ] && echo ", CPU $cpu"), $ct_total samples over $duration_s s:"
    echo "              min $ct_min µs, avg $ct_avg µs, p99 $ct_p99 µs, p99.9 $ct_p999 µs, max $ct_max µs (budget $budget_us µs of $period_us µs)"
  else
    echo "cyclictest    not run${ct_note:+: $ct_note}"
  fi
  echo
  if [ ${#missing[@]} -eq 0 ]; then
    echo "READY: nothing missing for a $period_us µs period."
  else
    echo "NOT READY. Missing:"
    for m in "${missing[@]}"; do echo "  - $m"; done
  fi
  if [ ${#advice[@]} -gt 0 ]; then
    echo "Advice:"
    for m in "${advice[@]}"; do echo "  - $m"; done
  fi
  if [ ${#not_checked[@]} -gt 0 ]; then
    echo "Not checked:"
    for m in "${not_checked[@]}"; do echo "  - $m"; done
  fi
fi
[ $ready = yes ] && exit 0 || exit 1
