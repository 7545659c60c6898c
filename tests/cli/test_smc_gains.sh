# CLI: smc-gains writes the "smc" section from the uncertainty bounds; check-config reports the
# gain checks (a failed sufficient condition is a warning, not exit 4).
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.9 -o t.json -q
# master saturation: (3.48) bound (0.1 + 1 + 0.25 * 10) / 0.8 = 4.5, K = 1.5 * 4.5 = 6.75;
# slave super-twisting with C = 5: k2 = 1.5 * 5 / 0.8 = 9.375, k1 bound (Levant 1993, both gain bounds)
# sqrt(4*5*(1.25*9.375 + 5)/(0.8^2 (0.8*9.375 - 5))) = 14.45629188, k1 = 21.68443782
expect_exit 0 "$TT" smc-gains --tuning t.json -o s.json --m-hat 1.2 --b-hat 2.6 --zeta-min 0.8 \
  --zeta-max 1.25 --disturbance 1 --slave-law super_twisting --rho-rate 5 --slave-delay-samples 3 -q
expect_grep '"smc"' s.json
expect_grep '"K": 6.75' s.json
expect_grep '"k2": 9.375' s.json
expect_grep '"k1": 21.684437824' s.json
expect_grep '"delay_samples": 3' s.json
expect_grep '"history"' s.json
expect_grep 'smc_bound_3.48' out.txt
expect_exit 0 "$TT" check-config s.json
expect_grep 'smc gain checks' out.txt
expect_grep 'sta_k1' out.txt
expect_exit 0 "$TT" check-config s.json --json
expect_grep '"smc_checks"' out.txt
expect_grep '"holds": true' out.txt
# a gain below its bound: warning only, exit 0
sed 's/"K": 6.75/"K": 4.4/' s.json > low.json
expect_exit 0 "$TT" check-config low.json
expect_grep 'WARNING: does not hold' out.txt
expect_exit 0 "$TT" check-config low.json --json
expect_grep '"holds": false' out.txt
# bad smc section: exit 3 naming the JSON path
sed 's/"law": "saturation"/"law": "twisting"/' s.json > bad.json
expect_exit 3 "$TT" check-config bad.json
expect_grep 'at /smc/master/law' err.txt
# redesign only the master with its own law; the slave entry is kept
expect_exit 0 "$TT" smc-gains --tuning s.json -o s2.json --devices master --m-hat 1.1 --master-law suboptimal \
  --rho-rate 1 --zeta-min 0.8 --zeta-max 1.25 -q
expect_grep '"law": "suboptimal"' s2.json
expect_grep '"k1": 21.684437824' s2.json
expect_exit 0 "$TT" check-config s2.json
expect_grep 'suboptimal_3.58' out.txt
# usage errors: exit 2
expect_exit 2 "$TT" smc-gains --tuning t.json -o x.json
expect_grep 'm-hat' err.txt
expect_exit 2 "$TT" smc-gains --tuning t.json -o x.json --m-hat 1 --law super_twisting
expect_exit 2 "$TT" smc-gains --tuning t.json -o x.json --m-hat 1 --safety-factor 0.5
expect_exit 2 "$TT" smc-gains --tuning t.json -o x.json --m-hat 1 --law twisting
expect_exit 2 "$TT" smc-gains --tuning t.json -o t.json --m-hat 1
[ ! -e x.json ]
